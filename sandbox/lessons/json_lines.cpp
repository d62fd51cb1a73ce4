#include "lessons/json_lines.h"

#include <vector>

namespace rad::lessons {

std::string pointerToken(const std::string& key) {
    std::string out;
    for (char c : key) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}

namespace {

// One open container while scanning: an object (its current key) or an array (its current index).
struct Frame {
    bool object = false;
    bool expecting_key = false;
    std::string key;
    long index = 0;
    std::string pointer;  // of the container itself
};

}  // namespace

JsonLines::JsonLines(const std::string& text) {
    std::vector<Frame> stack;
    int line = 1;
    // The pointer of a value that starts now, in the innermost container.
    auto child = [&]() -> std::string {
        if (stack.empty()) return "";
        const Frame& top = stack.back();
        return top.pointer + "/" + (top.object ? pointerToken(top.key) : std::to_string(top.index));
    };
    auto valueStarts = [&]() -> std::string {
        const std::string pointer = child();
        if (!stack.empty() && !stack.back().object) lines_.emplace(pointer, line);  // an array element
        return pointer;
    };
    lines_[""] = 1;
    std::size_t i = 0;
    while (i < text.size()) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            ++i;
        } else if (c == '{' || c == '[') {
            Frame frame;
            frame.object = c == '{';
            frame.expecting_key = frame.object;
            frame.pointer = valueStarts();
            stack.push_back(frame);
            ++i;
        } else if (c == '}' || c == ']') {
            if (!stack.empty()) stack.pop_back();
            ++i;
        } else if (c == ',') {
            if (!stack.empty()) {
                if (stack.back().object) stack.back().expecting_key = true;
                else ++stack.back().index;
            }
            ++i;
        } else if (c == '"') {
            // A string: a key (an object expecting one) or a value. Escapes are kept as
            // written but for \" and \\, which is enough for the keys of a lesson file.
            const int start_line = line;
            std::string value;
            ++i;
            while (i < text.size() && text[i] != '"') {
                if (text[i] == '\\' && i + 1 < text.size()) {
                    const char e = text[i + 1];
                    value += (e == '"' || e == '\\' || e == '/') ? std::string(1, e) : std::string{'\\', e};
                    i += 2;
                    continue;
                }
                if (text[i] == '\n') ++line;
                value += text[i++];
            }
            ++i;  // the closing quote
            if (!stack.empty() && stack.back().object && stack.back().expecting_key) {
                stack.back().key = value;
                stack.back().expecting_key = false;
                lines_.emplace(child(), start_line);
            } else {
                valueStarts();
            }
        } else if (c == ' ' || c == '\t' || c == '\r' || c == ':') {
            ++i;
        } else {
            // A number, true, false or null: one token up to the next delimiter.
            valueStarts();
            while (i < text.size() && text[i] != ',' && text[i] != '}' && text[i] != ']' && text[i] != '\n' &&
                   text[i] != ' ' && text[i] != '\t' && text[i] != '\r')
                ++i;
        }
    }
}

int JsonLines::line(const std::string& pointer) const {
    std::string p = pointer;
    while (true) {
        const auto it = lines_.find(p);
        if (it != lines_.end()) return it->second;
        const std::size_t slash = p.rfind('/');
        if (slash == std::string::npos) return 1;
        p = p.substr(0, slash);
    }
}

}  // namespace rad::lessons
