// `radiosity-sandbox [--plugin FILE.so] [SCENE]`: the windowed sandbox (see app.h for the window, options.h
// for the command line, presets and scripted mode).
//
// Exit status: 0 success, 1 no display, 2 bad input (one line naming the file), 3
// numerical failure, 4 internal error.
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "app.h"
#include "core/errors.h"
#include "core/plugin.h"

int main(int argc, char** argv) {
    try {
        argc = rad::loadPluginsFromArguments(argc, argv);  // --plugin FILE.so, repeatable (core/plugin.h)
    } catch (const rad::UserError& e) {
        std::cerr << "radiosity-sandbox: " << e.what() << '\n';
        return 2;
    }
    sandbox::Options options;
    if (const int code = sandbox::parseCommandLine(argc, argv, options); code >= 0) return code;
    try {
        if (!options.preset.empty()) {
            const sandbox::Options from_command_line = options;
            sandbox::applyPreset(options.preset, options, from_command_line);
        }
        // Everything the user gave is checked (scene, kernels) before a window opens.
        sandbox::App app(options);
        const char* display = std::getenv("DISPLAY");
        if (!display || !*display) {
            std::fprintf(stderr,
                         "radiosity-sandbox: no display (DISPLAY is not set); run it under a virtual X server: "
                         "xvfb-run -a -s \"-screen 0 1920x1080x24\" build/bin/radiosity-sandbox [SCENE]\n");
            return 1;
        }
        return app.run();
    } catch (const rad::UserError& e) {
        std::cerr << "radiosity-sandbox: " << e.what() << '\n';
        return 2;
    } catch (const rad::NumericalError& e) {
        std::cerr << "radiosity-sandbox: numerical failure: " << e.what() << '\n';
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "radiosity-sandbox: internal error: " << e.what() << '\n';
        return 4;
    }
}
