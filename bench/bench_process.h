// What the benchmarks share to time the whole `radiosity solve` process, as a user waits for
// it (fork, exec, wait: start-up, scene loading and outputs included), and to read back its
// run.json. Header-only: each bench_*.cpp is its own program.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace rad::bench {

struct Process {
    bool ok = false;
    bool killed = false;                 // stopped (SIGTERM) past the time limit
    std::string failure;                 // why not ok: the exit status and the command's own output
    double wall = 0, cpu = 0, peak = 0;  // from outside: seconds, seconds (user + system), bytes
    nlohmann::json report;               // its run.json
};

// A program built beside this benchmark's own executable (all are built into bin/):
// `radiosity`, `radiosity-sandbox`.
inline std::optional<std::filesystem::path> programBeside(const char* argv0, const char* name) {
    std::error_code error;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
    std::filesystem::path program = (error ? std::filesystem::path(argv0) : self).parent_path() / name;
    if (access(program.c_str(), X_OK) != 0) return std::nullopt;
    return program;
}
inline std::optional<std::filesystem::path> radiosityBeside(const char* argv0) { return programBeside(argv0, "radiosity"); }

// `PROGRAM ARGS...`, timed from outside; its output goes to `log`. Past `limit_s` seconds (0: no
// limit) it is sent SIGTERM (`radiosity` stops within a second and leaves no output folder) and
// reported as killed. ok: it exited with status 0.
inline Process runProgram(const std::filesystem::path& program, std::vector<std::string> args,
                          const std::filesystem::path& log, double limit_s = 0.0) {
    args.insert(args.begin(), program.string());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    Process r;
    std::fflush(stdout);
    std::fflush(stderr);
    // posix_spawn, as `radiosity study` starts its runs: a fork would first copy this benchmark's
    // own address space (its traced scenes, its threads), and that time would be the child's.
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&files, STDOUT_FILENO, STDERR_FILENO);
    pid_t pid = -1;
    const auto start = std::chrono::steady_clock::now();
    const int spawned = posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&files);
    if (spawned != 0) return r.failure = "cannot start " + args[0] + " (" + std::strerror(spawned) + ")", r;
    int status = 0;
    rusage usage{};
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    if (limit_s <= 0.0) {
        while (wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {}
    } else {
        for (;;) {
            const pid_t done = wait4(pid, &status, WNOHANG, &usage);
            if (done == pid) break;
            if (done < 0 && errno != EINTR) return r.failure = "wait failed", r;
            if (!r.killed && elapsed() > limit_s) {
                kill(pid, SIGTERM);
                r.killed = true;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    }
    r.wall = elapsed();
    r.cpu = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) + 1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    r.peak = double(usage.ru_maxrss) * 1024.0;  // ru_maxrss: kilobytes
    if (r.killed) {
        r.failure = "killed after " + std::to_string(int(limit_s)) + " s";
        return r;
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        std::ifstream said(log);
        std::string text((std::istreambuf_iterator<char>(said)), std::istreambuf_iterator<char>());
        r.failure = (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                       : "killed by signal " + std::to_string(WTERMSIG(status))) + ": " + text;
        return r;
    }
    r.ok = true;
    return r;
}

// `radiosity solve ARGS... --out WORK/out --force --quiet`, timed (runProgram), with its run.json;
// its output goes to WORK/log.txt.
inline Process runSolve(const std::filesystem::path& radiosity, std::vector<std::string> args,
                        const std::filesystem::path& work, double limit_s = 0.0) {
    const std::filesystem::path out = work / "out";
    args.insert(args.begin(), "solve");
    args.insert(args.end(), {"--out", out.string(), "--force", "--quiet"});
    Process r = runProgram(radiosity, args, work / "log.txt", limit_s);
    if (!r.ok) return r;
    r.ok = false;
    try {
        std::ifstream in(out / "run.json");
        r.report = nlohmann::json::parse(in);
        r.ok = true;
    } catch (const std::exception& e) {
        r.failure = (out / "run.json").string() + ": " + e.what();
    }
    return r;
}

// The median by wall time of `repeats` runs (in a fresh temporary folder), or the first failure.
inline Process medianSolve(const std::filesystem::path& radiosity, const std::vector<std::string>& args, int repeats,
                           const std::string& tag) {
    const std::filesystem::path work = std::filesystem::temp_directory_path() / (tag + "." + std::to_string(getpid()));
    std::filesystem::create_directories(work);
    std::vector<Process> runs;
    for (int rep = 0; rep < std::max(repeats, 1); ++rep) {
        runs.push_back(runSolve(radiosity, args, work));
        if (!runs.back().ok) break;
    }
    std::filesystem::remove_all(work);
    if (!runs.back().ok) return runs.back();
    std::sort(runs.begin(), runs.end(), [](const Process& a, const Process& b) { return a.wall < b.wall; });
    return runs[runs.size() / 2];
}

}  // namespace rad::bench
