// Small OpenGL helpers for the sandbox: a framebuffer object that a VTK view renders into
// and ImGui shows as an image, a plain RGBA texture for the images the sandbox draws
// itself (form-factor heat map, hemicube item buffer), pixel read-back and PNG writing.
// GLEW is included here, once, before any other GL header.
#pragma once

#include <GL/glew.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sandbox {

// RGBA8 pixels, top row first (the order PNG files and the checker use).
struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;
    // From 8-bit RGB pixels (row 0 at the top, as rad::fig::Image holds them), opaque.
    static Image fromRgb(int width, int height, const std::vector<std::uint8_t>& rgb);
};

// Colour texture + depth renderbuffer; resize() keeps it at the size the view is shown at.
class Framebuffer {
public:
    Framebuffer() = default;
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;
    ~Framebuffer();
    void resize(int width, int height);  // (re)creates when the size changes
    GLuint id() const { return fbo_; }
    GLuint texture() const { return color_; }
    int width() const { return width_; }
    int height() const { return height_; }
    Image read() const;  // the colour attachment, top row first

private:
    GLuint fbo_ = 0, color_ = 0, depth_ = 0;
    int width_ = 0, height_ = 0;
};

// A texture filled from CPU pixels (top row first); nearest filtering, so pixels stay crisp.
class Texture {
public:
    Texture() = default;
    Texture(const Texture&) = delete;
    Texture& operator=(const Texture&) = delete;
    ~Texture();
    void upload(const Image& image);
    GLuint id() const { return id_; }
    int width() const { return width_; }
    int height() const { return height_; }
    const Image& image() const { return image_; }

private:
    GLuint id_ = 0;
    int width_ = 0, height_ = 0;
    Image image_;
};

// The default framebuffer's back buffer (the whole window), top row first.
Image readWindow(int width, int height);
// Writes a PNG (stb_image_write); throws rad::UserError naming the file on failure.
void writePng(const std::string& path, const Image& image);
// Reads the GL error flag(s) so that a stale error (glewInit on a core profile) is not
// blamed on VTK later.
void clearGlErrors();

}  // namespace sandbox
