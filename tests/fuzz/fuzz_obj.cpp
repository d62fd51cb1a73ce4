// libFuzzer target: the OBJ + MTL reader (rad::loadScene on a .obj). The input is split
// at the first line "#MTL" into the OBJ text and the text of "fuzz.mtl", which the OBJ
// can load with "mtllib fuzz.mtl"; both are written to a private temporary folder.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string input(reinterpret_cast<const char*>(data), size);
    const std::string marker = "\n#MTL\n";
    std::string obj = input, mtl;
    if (const std::size_t at = input.find(marker); at != std::string::npos) {
        obj = input.substr(0, at + 1);
        mtl = input.substr(at + marker.size());
    }
    const std::string& dir = rad_fuzz::tempDir();
    rad_fuzz::writeFile(dir + "/fuzz.mtl", mtl);
    rad_fuzz::writeFile(dir + "/fuzz.obj", obj);
    rad_fuzz::loadAndCheck(dir + "/fuzz.obj");
    return 0;
}
