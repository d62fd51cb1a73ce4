// The bad-input corpus (tests/bad_inputs/) through the real command, `radiosity solve`:
// malformed OBJ and MTL files, non-finite and degenerate geometry, empty scenes, JSON
// syntax errors and wrong types, unknown kernels and parameters, out-of-range values, an
// unwritable output folder and the memory guard. Each must exit 2 with ONE line on
// stderr that names the file (and line, where there is one) and what is wrong, leave no
// output folder (nor a partial one), and touch nothing else: the corpus folder and the
// folder the output would go to are compared before and after every case.
// (tests/test_scene_loader.cpp checks the loader's messages directly; tests/test_cli.cpp
// a first handful through the command. The cases here are others.)
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kRadiosity = std::string(RAD_BINARY_DIR) + "/bin/radiosity";
const fs::path kCorpus = fs::path(RAD_SOURCE_DIR) / "tests" / "bad_inputs";

std::string slurp(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

std::vector<std::string> linesOf(const std::string& text) {
    std::vector<std::string> lines;
    std::stringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

// Every entry under a folder with its size and modification time.
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> listing(const fs::path& dir) {
    std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> out;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        std::error_code ec;
        const std::uintmax_t size = entry.is_regular_file(ec) ? entry.file_size(ec) : 0;
        out[fs::relative(entry.path(), dir).string()] = {size, entry.last_write_time(ec)};
    }
    return out;
}

struct CommandResult {
    int status = -1;
    std::string out, err;
    double seconds = 0;
};

class BadInputs : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("rad_bad_inputs_" + std::to_string(::getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(work());
        fs::create_directories(dir_ / "logs");
    }
    void TearDown() override {
        std::error_code ec;
        for (const auto& entry : fs::recursive_directory_iterator(dir_, ec))
            fs::permissions(entry.path(), fs::perms::owner_all, fs::perm_options::add, ec);
        fs::remove_all(dir_, ec);
    }

    // The folder the output would be written in (empty before and after a rejected run).
    fs::path work() const { return dir_ / "work"; }
    fs::path out() const { return work() / "out"; }

    CommandResult run(const std::string& arguments) const {
        const fs::path out_log = dir_ / "logs" / "stdout", err_log = dir_ / "logs" / "stderr";
        const std::string command =
            kRadiosity + " " + arguments + " >" + out_log.string() + " 2>" + err_log.string();
        const auto start = std::chrono::steady_clock::now();
        const int raw = std::system(command.c_str());
        CommandResult r;
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        r.out = slurp(out_log);
        r.err = slurp(err_log);
        return r;
    }

    // `radiosity solve SCENE EXTRA --out work/out` must be refused: exit 2, one line on
    // stderr holding every part of `expect`, no output and nothing else changed.
    void expectRefused(const fs::path& scene, const std::string& extra, const std::vector<std::string>& expect,
                       const std::string& out_arg = "") {
        const std::string arguments = "solve " + scene.string() + (extra.empty() ? "" : " " + extra) + " --out " +
                                      (out_arg.empty() ? out().string() : out_arg);
        SCOPED_TRACE(arguments);
        const auto corpus_before = listing(kCorpus);
        const CommandResult r = run(arguments);
        EXPECT_EQ(r.status, 2) << r.err;
        const std::vector<std::string> lines = linesOf(r.err);
        ASSERT_EQ(lines.size(), 1u) << "stderr must be one line:\n" << r.err;
        EXPECT_EQ(r.err.back(), '\n');
        const std::string& line = lines[0];
        EXPECT_EQ(line.rfind("radiosity: ", 0), 0u) << line;
        for (const std::string& part : expect) EXPECT_NE(line.find(part), std::string::npos) << "no '" << part << "' in: " << line;
        EXPECT_EQ(line.find("internal error"), std::string::npos) << line;
        EXPECT_FALSE(fs::exists(out())) << "an output folder was left";
        EXPECT_TRUE(fs::is_empty(work())) << "something was left beside the output folder";
        EXPECT_EQ(listing(kCorpus), corpus_before) << "the corpus folder was changed";
    }

    // A corpus file refused with its one line "FILE[:LINE]: ... what ...".
    void expectFileRefused(const std::string& file, int line, const std::vector<std::string>& what,
                           const std::string& named = "") {
        std::vector<std::string> expect = what;
        const std::string shown = named.empty() ? file : named;
        expect.push_back("/" + shown + (line > 0 ? ":" + std::to_string(line) + ":" : ": "));
        expectRefused(kCorpus / file, "", expect);
    }

    fs::path dir_;
};

TEST_F(BadInputs, CorpusIsPresent) {
    ASSERT_TRUE(fs::is_directory(kCorpus));
    EXPECT_GE(std::distance(fs::directory_iterator(kCorpus), fs::directory_iterator{}), 60);
}

// ---- OBJ ----------------------------------------------------------------------------------

TEST_F(BadInputs, ObjBadFaceIndices) {
    expectFileRefused("face_index_zero.obj", 6, {"bad vertex reference '0'", "non-zero integer"});
    expectFileRefused("face_index_before_first.obj", 6, {"'-5' points before the first vertex"});
    expectFileRefused("face_index_past_end.obj", 6, {"refers to vertex 7", "only 5 vertices"});
    expectFileRefused("face_index_not_integer.obj", 6, {"bad vertex reference '2.0'"});
    expectFileRefused("face_corner_four_parts.obj", 6, {"bad vertex reference '1/1/1/1'"});
    // Texture coordinates and normals are not used, but must exist when referenced.
    expectFileRefused("face_texcoord_past_end.obj", 7, {"texture coordinate 5", "only 2"});
    expectFileRefused("face_normal_past_end.obj", 6, {"normal 3", "only 1"});
}

TEST_F(BadInputs, ObjMissingFaceIndices) {
    expectFileRefused("face_missing_vertex_index.obj", 6, {"bad vertex reference '/1'"});
    expectFileRefused("face_one_vertex.obj", 6, {"a face needs at least 3"});
}

TEST_F(BadInputs, ObjNonNumericFields) {
    expectFileRefused("vertex_not_a_number.obj", 6, {"'zero' is not a number"});
    expectFileRefused("vertex_trailing_junk.obj", 4, {"'1,5' is not a number"});
    expectFileRefused("kd_not_a_number.obj", 2, {"Kd", "'half' is not a number"}, "kd_not_a_number.mtl");
}

TEST_F(BadInputs, ObjTruncated) {
    expectFileRefused("truncated_vertex.obj", 7, {"vertex needs 3 coordinates", "got 2"});
    expectFileRefused("truncated_face.obj", 6, {"a face needs at least 3"});
}

TEST_F(BadInputs, ObjBinaryGarbage) {
    expectFileRefused("binary_garbage.obj", 1, {"not a text file: byte 0x0e in column 3"});
    expectFileRefused("png_named_obj.obj", 2, {"not a text file: byte 0x1a in column 1"});
    // A valid square followed by bytes that are not text: refused at the line they are on.
    expectFileRefused("text_then_binary.obj", 7, {"not a text file: byte 0x00 in column 1"});
}

TEST_F(BadInputs, NonFiniteCoordinates) {
    expectFileRefused("nan_coordinate.obj", 3, {"'NaN' is not finite"});
    expectFileRefused("inf_coordinate.obj", 4, {"'-inf' is not finite"});
    expectFileRefused("overflow_coordinate.obj", 4, {"'1e999' is not finite"});
    expectFileRefused("json_nan_literal.json", 4, {"JSON syntax error"});
    expectFileRefused("json_coordinate_overflow.json", 5, {"number overflow"});
}

TEST_F(BadInputs, ZeroAreaAndDuplicateVertexFaces) {
    expectFileRefused("zero_area.obj", 6, {"zero area"});
    expectFileRefused("duplicate_vertex.obj", 6, {"fewer than 3 distinct vertices (2 distinct of 3)"});
    expectFileRefused("same_vertex_three_times.obj", 6, {"fewer than 3 distinct vertices (1 distinct of 3)"});
    expectFileRefused("json_zero_area.json", 5, {"zero area"});
    expectFileRefused("json_duplicate_vertex.json", 4, {"fewer than 3 distinct vertices (2 distinct of 4)"});
}

TEST_F(BadInputs, EmptyScenes) {
    expectFileRefused("empty.obj", 0, {"the scene has no polygons"});
    expectFileRefused("comments_only.obj", 0, {"the scene has no polygons"});
    expectFileRefused("no_faces.obj", 0, {"the scene has no polygons"});
    expectFileRefused("json_empty_file.json", 1, {"JSON syntax error", "unexpected end of input"});
    expectFileRefused("json_empty_object.json", 0, {"the scene needs \"obj\""});
    expectFileRefused("json_no_surfaces.json", 3, {"surfaces is empty"});
}

// ---- MTL ----------------------------------------------------------------------------------

TEST_F(BadInputs, MissingMtl) {
    expectFileRefused("missing_mtl.obj", 2, {"cannot open material library 'nowhere.mtl'"});
}

TEST_F(BadInputs, UnreadableMtl) {
    if (::geteuid() == 0) GTEST_SKIP() << "running as root, which can read a file with mode 000";
    const fs::path scene = dir_ / "scene";
    fs::create_directories(scene);
    fs::copy_file(kCorpus / "good.mtl", scene / "locked.mtl");
    std::ofstream(scene / "locked.obj") << "mtllib locked.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl white\nf 1 2 3\n";
    fs::permissions(scene / "locked.mtl", fs::perms::none);
    // Either the library is skipped as unreadable (the OBJ's line) or named itself.
    expectRefused(scene / "locked.obj", "", {"locked.", "mtl"});
    const CommandResult r = run("solve " + (scene / "locked.obj").string() + " --out " + out().string());
    EXPECT_TRUE(r.err.find("locked.obj:1:") != std::string::npos || r.err.find("locked.mtl") != std::string::npos)
        << r.err;
}

TEST_F(BadInputs, KdOutsideZeroOneAndNegativeKe) {
    expectFileRefused("kd_negative.obj", 2, {"Kd red reflectance -0.25", "outside [0, 1]"}, "kd_negative.mtl");
    expectFileRefused("kd_above_one.obj", 3, {"Kd blue reflectance 1.0001", "outside [0, 1]"}, "kd_above_one.mtl");
    expectFileRefused("kd_nan.obj", 2, {"non-finite"}, "kd_nan.mtl");
    expectFileRefused("ke_negative.obj", 3, {"Ke blue radiance -1", "negative"}, "ke_negative.mtl");
    expectFileRefused("ke_infinite.obj", 3, {"non-finite"}, "ke_infinite.mtl");
    expectFileRefused("json_reflectance_negative.json", 4, {"green reflectance -0.01 is outside [0, 1]"});
    expectFileRefused("json_emission_negative.json", 4, {"blue emitted_radiance", "negative"});
}

// ---- JSON ---------------------------------------------------------------------------------

TEST_F(BadInputs, JsonSyntaxErrors) {
    expectFileRefused("json_trailing_comma.json", 4, {"JSON syntax error"});
    expectFileRefused("json_missing_comma.json", 4, {"JSON syntax error"});
    expectFileRefused("json_unterminated_string.json", 2, {"JSON syntax error"});
    expectFileRefused("json_single_quotes.json", 2, {"JSON syntax error"});
    expectFileRefused("json_comment.json", 2, {"JSON syntax error"});
    expectFileRefused("json_truncated.json", 4, {"JSON syntax error", "end of input"});
}

TEST_F(BadInputs, JsonWrongTypes) {
    expectFileRefused("json_polygons_object.json", 4, {"polygons must be an array", "not an object"});
    expectFileRefused("json_vertex_number.json", 5, {"must be an array of three numbers", "not a number"});
    expectFileRefused("json_coordinate_string.json", 5, {"must be a number, not a string"});
    expectFileRefused("json_name_number.json", 3, {"name must be a string, not a number"});
    expectFileRefused("json_surfaces_null.json", 3, {"surfaces must be an array", "not null"});
    expectFileRefused("json_reflectance_two.json", 4, {"reflectance must be a number or an array of three"});
    expectFileRefused("json_camera_position_strings.json", 6, {"camera.position must be a number"});
    expectFileRefused("json_pipeline_solver_number.json", 7, {"pipeline.solver must be a string"});
    expectFileRefused("json_unknown_top_key.json", 6, {"unknown key \"renderer\"", "valid keys"});
    // "obj" naming a folder: the JSON file's line, not only the folder's name.
    expectFileRefused("json_obj_is_directory.json", 2, {"not a regular file"});
}

// "obj" with extra "surfaces" and "materials" overrides (issue 14, point 4): each refusal
// names the JSON file and the line of the offending key or value.
TEST_F(BadInputs, JsonMaterialsOverrides) {
    expectFileRefused("json_materials_unknown_name.json", 4, {"no material \"whte\"", "its materials: lamp, white"});
    expectFileRefused("json_materials_unknown_key.json", 5,
                      {"unknown key \"Kd\" in a material", "valid keys: reflectance, emitted_radiance, emitted_radiosity"});
    expectFileRefused("json_materials_reflectance_above_one.json", 5,
                      {"material \"white\": blue reflectance 1.25 is outside [0, 1]"});
    expectFileRefused("json_materials_both_emissions.json", 5, {"material \"lamp\"", "not both"});
    expectFileRefused("json_materials_emission_negative.json", 4,
                      {"material \"white\": green emitted_radiosity -0.5 is negative"});
    expectFileRefused("json_materials_empty_override.json", 4, {"material \"white\" changes nothing"});
    expectFileRefused("json_materials_not_object.json", 3, {"materials must be an object", "not an array"});
    expectFileRefused("json_materials_without_obj.json", 6, {"\"materials\" overrides the materials of an OBJ file"});
}

TEST_F(BadInputs, JsonObjWithExtraSurfaces) {
    expectFileRefused("json_obj_surface_name_clash.json", 4,
                      {"surface name \"floor\" is used twice", "the OBJ file has a surface of that name"});
    expectFileRefused("json_obj_light_zero_area.json", 5, {"zero area"});
}

// ---- Kernels and parameters ---------------------------------------------------------------

TEST_F(BadInputs, UnknownKernelsAndParameters) {
    // In the scene's pipeline block (the message names the file and the entry).
    expectFileRefused("json_unknown_solver.json", 7, {"pipeline.solver", "unknown solver kernel 'jacobbi'", "valid kernels"});
    expectFileRefused("json_unknown_form_factors.json", 7, {"pipeline.form_factors", "'radiance'", "valid kernels"});
    expectFileRefused("json_unknown_mesher_parameter.json", 7, {"pipeline.mesher", "no parameter 'edge'", "valid keys: max_edge"});
    // On the command line.
    const fs::path good = kCorpus / "good_square_pair.json";
    expectRefused(good, "--mesher voronoi", {"--mesher", "unknown mesher kernel 'voronoi'", "valid kernels"});
    expectRefused(good, "--form-factors hemicubes", {"--form-factors", "'hemicubes'", "valid kernels"});
    expectRefused(good, "--mesher none:max_edge=1", {"--mesher", "'none' has no parameter 'max_edge'"});
    expectRefused(good, "--form-factors montecarlo:rays=10", {"--form-factors", "no parameter 'rays'", "valid keys"});
    expectRefused(good, "--solver jacobi:tolerance", {"'tolerance' is not key=value"});
    expectRefused(good, "--solver :tolerance=1", {"missing kernel name"});
    // Empty items: a trailing comma, two commas, nothing after the colon.
    expectRefused(good, "--solver jacobi:tolerance=1e-3,", {"'' is not key=value"});
    expectRefused(good, "--solver jacobi:tolerance=1e-3,,max_iterations=9", {"'' is not key=value"});
    expectRefused(good, "--solver jacobi:", {"'' is not key=value"});
}

TEST_F(BadInputs, OutOfRangeParameters) {
    expectFileRefused("json_samples_zero.json", 7, {"pipeline.form_factors", "samples=0", "out of range"});
    expectFileRefused("json_max_edge_negative.json", 7, {"pipeline.mesher", "max_edge=-1", "out of range"});
    const fs::path good = kCorpus / "good_square_pair.json";
    expectRefused(good, "--form-factors montecarlo:samples=0", {"--form-factors", "samples=0", "out of range"});
    expectRefused(good, "--form-factors montecarlo:samples=many", {"samples=many", "not an integer"});
    expectRefused(good, "--mesher uniform:max_edge=-0.5", {"max_edge=-0.5", "out of range"});  // 0: from the scene
    expectRefused(good, "--mesher uniform:elements=0", {"elements=0", "out of range"});
    expectRefused(good, "--mesher uniform:max_edge=nan", {"max_edge=nan", "not a finite number"});
    expectRefused(good, "--solver southwell:tolerance=2", {"tolerance=2", "out of range"});
    expectRefused(good, "--solver jacobi:max_iterations=0", {"max_iterations=0", "out of range"});
    expectRefused(good, "--solver gauss_seidel:step=diagonal", {"step=diagonal", "not one of the choices"});
    expectRefused(good, "--form-factors hemicube:resolution=7", {"resolution=7", "out of range"});
    expectRefused(good, "--threads 2000", {"--threads"});
    // Refused when the kernel is built, after meshing: one line with --quiet.
    expectRefused(good, "--quiet --form-factors hemicube:resolution=9", {"resolution must be an even integer"});
}

// ---- Output folder ------------------------------------------------------------------------

TEST_F(BadInputs, UnwritableOutputFolder) {
    const fs::path good = kCorpus / "good_square_pair.json";
    // The folder above --out is a regular file.
    std::ofstream(dir_ / "plain.txt") << "not a folder\n";
    expectRefused(good, "", {"plain.txt", "no such folder for --out"}, (dir_ / "plain.txt" / "out").string());
    // The folder above --out does not exist.
    expectRefused(good, "", {"missing", "no such folder for --out"}, (dir_ / "missing" / "out").string());
    // A file system that refuses new folders (even to root).
    if (fs::is_directory("/sys")) expectRefused(good, "", {"/sys/rad_out", "cannot write here"}, "/sys/rad_out");
    // A folder without write permission (not for root, who may write anyway).
    if (::geteuid() != 0) {
        fs::create_directories(dir_ / "locked");
        fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec);
        expectRefused(good, "", {"locked", "cannot write here"}, (dir_ / "locked" / "out").string());
        EXPECT_TRUE(fs::is_empty(dir_ / "locked"));
    }
    EXPECT_EQ(slurp(dir_ / "plain.txt"), "not a folder\n");
}

// ---- Memory guard -------------------------------------------------------------------------

TEST_F(BadInputs, MemoryGuardRefusesAFineMeshBeforeAllocating) {
    // 125,000 elements: a dense F of 125 GB, more than this machine has. The guard must
    // refuse it from the element count alone, quickly, and before the form-factor stage
    // allocates anything (an attempt would end in bad_alloc or the OOM killer instead).
    const fs::path good = kCorpus / "good_square_pair.json";
    const CommandResult timing = run("solve " + good.string() + " --quiet --mesher uniform:max_edge=0.004 --memory-budget 0.01 --out " +
                           out().string());
    EXPECT_LT(timing.seconds, 120.0);
    expectRefused(good, "--quiet --mesher uniform:max_edge=0.004 --memory-budget 0.01",
                  {"good_square_pair.json", "125000 elements", "memory budget of 0.01 GB"});
    // The direct solver needs three such matrices.
    expectRefused(good, "--quiet --mesher uniform:max_edge=0.02 --solver direct --memory-budget 0.01",
                  {"5000 elements need 0.6 GB", "memory budget"});
}

// Errors raised after meshing (the memory guard, a kernel that rejects its parameters
// when built) come after progress; progress goes to stdout when stderr is not a terminal,
// so stderr is still the one line, however long the stages took (a sanitizer build is slow).
TEST_F(BadInputs, LateErrorsAreOneLineWithoutQuiet) {
    const fs::path good = kCorpus / "good_square_pair.json";
    expectRefused(good, "--mesher uniform:max_edge=0.004 --memory-budget 0.01", {"memory budget"});
    expectRefused(good, "--form-factors hemicube:resolution=9", {"resolution must be an even integer"});
}

// ---- Found by fuzzing (tests/fuzz/) ---------------------------------------------------------

// fuzz_spec: an integer parameter whose range ends at INT64_MAX (montecarlo's seed) printed
// its range through a double -> int64 conversion that overflows (UB, params.cpp
// describeRange), as "[0, -9223372036854775808]". The refusal itself is fine.
TEST_F(BadInputs, FuzzSpecBadSeedIsRefused) {
    expectRefused(kCorpus / "good_square_pair.json", "--form-factors montecarlo:seed=x", {"seed=x", "not an integer"});
}
TEST_F(BadInputs, FuzzSpecSeedRangeIsPrintedRight) {
    const CommandResult r = run("solve " + (kCorpus / "good_square_pair.json").string() +
                                " --form-factors montecarlo:seed=x --out " + out().string());
    EXPECT_EQ(r.err.find("-9223372036854775808"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("9223372036854775807"), std::string::npos) << r.err;
}

// fuzz_spec: a newline in a kernel spec comes back inside the message, which is then more
// than one line (the spec parser quotes its input as given; kernels/core/params.cpp and
// the registry's "unknown kernel" message). Crash input: bytes 0x10.. 0x0a ..; reduced
// here to "uni\nform".
TEST_F(BadInputs, FuzzSpecNewlineInKernelName) {
    expectRefused(kCorpus / "good_square_pair.json", "--mesher \"$(printf 'uni\\nform')\"", {"--mesher", "uni"});
    expectRefused(kCorpus / "good_square_pair.json", "--solver \"$(printf 'jacobi:tolerance=1\\nx')\"", {"--solver"});
}

// ---- Valid but dark -----------------------------------------------------------------------

TEST_F(BadInputs, NoEmitterSolvesToZeroWithAWarning) {
    const CommandResult r = run("solve " + (kCorpus / "no_emitter.json").string() + " --mesher uniform:max_edge=0.25 --out " +
                      out().string());
    ASSERT_EQ(r.status, 0) << r.err;
    std::ifstream elements(out() / "elements.csv");
    std::string line;
    std::getline(elements, line);
    int rows = 0;
    while (std::getline(elements, line)) {
        std::vector<std::string> fields;
        std::stringstream in(line);
        for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
        ASSERT_EQ(fields.size(), 19u) << line;  // ..., radiosity_r,g,b, parent
        for (int c = 12; c < 18; ++c) EXPECT_EQ(std::stod(fields[c]), 0.0) << line;
        ++rows;
    }
    EXPECT_EQ(rows, 32);
    // The warning says that nothing emits.
    bool warned = false;
    for (const std::string& l : linesOf(r.err))
        warned = warned || (l.find("warning") != std::string::npos && l.find("emit") != std::string::npos);
    EXPECT_TRUE(warned) << "no warning that nothing emits in:\n" << r.err;
    EXPECT_EQ(r.err.find("nan"), std::string::npos) << r.err;
}

}  // namespace
