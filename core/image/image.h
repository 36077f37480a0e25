// Float image buffers and writing them through OpenImageIO.
#pragma once

#include <string>
#include <vector>

namespace asperity {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<std::string> channel_names;
  std::vector<float> pixels;  // row-major, top row first, channels interleaved

  Image() = default;
  Image(int w, int h, std::vector<std::string> names)
      : width(w),
        height(h),
        channels(int(names.size())),
        channel_names(std::move(names)),
        pixels(std::size_t(w) * h * channels, 0.0f) {}

  float* at(int x, int y) { return pixels.data() + (std::size_t(y) * width + x) * channels; }
  const float* at(int x, int y) const {
    return pixels.data() + (std::size_t(y) * width + x) * channels;
  }
};

// Writes by extension: .exr as float with every channel, .png as 16-bit (the first 3 or 4
// channels, values as they are: linear data stays linear). The file appears complete or
// not at all: it is written to a temporary name in the same folder and renamed into place.
// Throws std::runtime_error with OpenImageIO's message on failure.
void write_image(const Image& image, const std::string& path);
// Throws OutputPathError (util/files.h) unless `path` is a usable .exr or .png output: what
// write_image checks first, and what a command checks before long work.
void check_image_path(const std::string& path);
Image read_image(const std::string& path);

}  // namespace asperity
