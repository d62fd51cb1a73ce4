// Where each key and each array element of a JSON text begins, by JSON pointer
// ("/steps/0/pipeline/mesher" -> 14), so that an error in a lesson file names its line.
// nlohmann::json parses the values; this scanner only follows the nesting and counts lines.
#pragma once

#include <map>
#include <string>

namespace rad::lessons {

class JsonLines {
public:
    JsonLines() = default;
    // The text must be valid JSON (parse it first): the scanner does not check the syntax.
    explicit JsonLines(const std::string& text);
    // The line of `pointer`, or of the nearest enclosing key or element that has one (1: none).
    int line(const std::string& pointer) const;

private:
    std::map<std::string, int> lines_;
};

// A key as one JSON-pointer token (RFC 6901: "~" -> "~0", "/" -> "~1").
std::string pointerToken(const std::string& key);

}  // namespace rad::lessons
