// sandbox-x-input: mouse input for the sandbox's gui tests, sent through the X server the
// way a user's mouse would arrive: the pointer is moved with XWarpPointer (the server
// generates the motion events, as for a real move) and buttons are pressed and released
// with ButtonPress / ButtonRelease events at the pointer, to the window under it.
// (xdotool's XTEST motion does not move Xvfb's pointer on these machines.)
//
//   sandbox-x-input STEP...        run in order; each STEP is one of
//     wait-window TEXT SECONDS     until a mapped top-level window whose name contains TEXT
//                                  exists (coordinates below are relative to it)
//     sleep SECONDS
//     click X Y                    move to (X, Y), press and release button 1
//     move X Y                     move to (X, Y) (e.g. off a widget, so its tooltip closes)
//     drag X0 Y0 X1 Y1             press button 1 at (X0, Y0), move to (X1, Y1) in 10 steps,
//                                  release
// Exit 0 when every step ran; 1 (with one line on stderr) when a window never appeared or
// the display cannot be opened; 2 for bad arguments.
#include <X11/Xlib.h>
#include <X11/Xutil.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace {

void sleepSeconds(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

bool nameContains(Display* display, Window window, const std::string& text) {
    char* name = nullptr;
    bool found = false;
    if (XFetchName(display, window, &name) && name) {
        found = std::strstr(name, text.c_str()) != nullptr;
        XFree(name);
    }
    return found;
}

Window findWindow(Display* display, const std::string& text) {
    Window root = DefaultRootWindow(display), parent = 0, *children = nullptr;
    unsigned count = 0;
    Window found = 0;
    if (!XQueryTree(display, root, &root, &parent, &children, &count)) return 0;
    for (unsigned k = 0; k < count && !found; ++k) {
        XWindowAttributes attributes;
        if (XGetWindowAttributes(display, children[k], &attributes) && attributes.map_state == IsViewable &&
            nameContains(display, children[k], text))
            found = children[k];
    }
    if (children) XFree(children);
    return found;
}

class Pointer {
public:
    Pointer(Display* display, Window window) : display_(display), window_(window) {}

    void moveTo(int x, int y) {  // window coordinates
        XWarpPointer(display_, None, window_, 0, 0, 0, 0, x, y);
        XSync(display_, False);
        x_ = x, y_ = y;
        sleepSeconds(0.03);
    }
    void button(bool press) {
        Window root = DefaultRootWindow(display_), child = 0;
        int root_x = 0, root_y = 0;
        XTranslateCoordinates(display_, window_, root, x_, y_, &root_x, &root_y, &child);
        XEvent event;
        std::memset(&event, 0, sizeof event);
        event.xbutton.type = press ? ButtonPress : ButtonRelease;
        event.xbutton.display = display_;
        event.xbutton.window = window_;
        event.xbutton.root = root;
        event.xbutton.time = CurrentTime;
        event.xbutton.x = x_, event.xbutton.y = y_;
        event.xbutton.x_root = root_x, event.xbutton.y_root = root_y;
        event.xbutton.state = press ? 0 : Button1Mask;
        event.xbutton.button = Button1;
        event.xbutton.same_screen = True;
        XSendEvent(display_, window_, True, press ? ButtonPressMask : ButtonReleaseMask, &event);
        XSync(display_, False);
        sleepSeconds(0.05);
    }

private:
    Display* display_;
    Window window_;
    int x_ = 0, y_ = 0;
};

int usage() {
    std::fprintf(stderr, "usage: sandbox-x-input [wait-window TEXT SECONDS | sleep S | click X Y | move X Y | drag X0 Y0 X1 Y1]...\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    Display* display = XOpenDisplay(nullptr);
    if (!display) {
        std::fprintf(stderr, "sandbox-x-input: cannot open the display (DISPLAY=%s)\n",
                     std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "");
        return 1;
    }
    Window window = 0;
    std::vector<std::string> args(argv + 1, argv + argc);
    auto number = [&](std::size_t k) { return k < args.size() ? std::atof(args[k].c_str()) : -1e9; };
    for (std::size_t k = 0; k < args.size();) {
        const std::string& step = args[k];
        if (step == "wait-window" && k + 2 < args.size()) {
            const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(number(k + 2));
            while (!(window = findWindow(display, args[k + 1])) && std::chrono::steady_clock::now() < deadline)
                sleepSeconds(0.1);
            if (!window) {
                std::fprintf(stderr, "sandbox-x-input: no window named '*%s*' within %s s\n", args[k + 1].c_str(),
                             args[k + 2].c_str());
                return 1;
            }
            k += 3;
        } else if (step == "sleep" && k + 1 < args.size()) {
            sleepSeconds(number(k + 1));
            k += 2;
        } else if (step == "move" && k + 2 < args.size()) {
            if (!window) {
                std::fprintf(stderr, "sandbox-x-input: move before wait-window\n");
                return 2;
            }
            Pointer(display, window).moveTo(int(number(k + 1)), int(number(k + 2)));
            k += 3;
        } else if ((step == "click" && k + 2 < args.size()) || (step == "drag" && k + 4 < args.size())) {
            if (!window) {
                std::fprintf(stderr, "sandbox-x-input: %s before wait-window\n", step.c_str());
                return 2;
            }
            Pointer pointer(display, window);
            pointer.moveTo(int(number(k + 1)), int(number(k + 2)));
            pointer.button(true);
            if (step == "drag") {
                const double x0 = number(k + 1), y0 = number(k + 2), x1 = number(k + 3), y1 = number(k + 4);
                for (int s = 1; s <= 10; ++s) pointer.moveTo(int(x0 + (x1 - x0) * s / 10), int(y0 + (y1 - y0) * s / 10));
            }
            pointer.button(false);
            k += step == "drag" ? 5 : 3;
        } else {
            return usage();
        }
    }
    XCloseDisplay(display);
    return 0;
}
