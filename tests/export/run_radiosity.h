// Runs build/bin/radiosity with `arguments` (a shell command line), its stdout and stderr
// captured together; for the tests of the command end to end.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rad::test {

struct CommandResult {
    int status;          // the exit status (-1: it did not exit)
    std::string output;  // stdout and stderr
};

inline CommandResult runRadiosity(const std::string& arguments) {
    const std::filesystem::path log =
        std::filesystem::temp_directory_path() / ("rad_command_" + std::to_string(::getpid()) + ".log");
    const std::string command = std::string(RAD_BINARY_DIR) + "/bin/radiosity " + arguments + " >" + log.string() + " 2>&1";
    const int raw = std::system(command.c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    std::filesystem::remove(log);
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

}  // namespace rad::test
