// libFuzzer target: the JSON scene reader (rad::loadScene on a .json). The input is the
// JSON text; beside it lie a small valid "room.obj" + "room.mtl", so that inputs with
// "obj": "room.obj" reach the OBJ path and the checks that follow it (camera, pipeline).
#include <cstddef>
#include <cstdint>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string& dir = rad_fuzz::tempDir();
    static const bool written = [&] {
        rad_fuzz::writeFile(dir + "/room.mtl", "newmtl white\nKd 0.5 0.5 0.5\nnewmtl lamp\nKd 0.7 0.7 0.7\nKe 1 1 1\n");
        rad_fuzz::writeFile(dir + "/room.obj",
                            "mtllib room.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n"
                            "g floor\nusemtl white\nf 1 2 3 4\ng lamp\nusemtl lamp\nf 1 5 6 2\n");
        return true;
    }();
    (void)written;
    rad_fuzz::writeFile(dir + "/fuzz.json", std::string(reinterpret_cast<const char*>(data), size));
    rad_fuzz::loadAndCheck(dir + "/fuzz.json");
    return 0;
}
