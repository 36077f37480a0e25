#include "asperity/image/image.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "asperity/util/files.h"

namespace asperity {

void check_image_path(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".png" && ext != ".exr")
    throw OutputPathError(path + ": unknown image format (use .exr or .png)");
  check_output_path(path);
}

void write_image(const Image& image, const std::string& path) {
  check_image_path(path);
  const bool png = std::filesystem::path(path).extension() == ".png";
  const int channels = png ? std::min(image.channels, 4) : image.channels;

  write_through_temporary(path, [&](const std::string& temporary) {
    auto out = OIIO::ImageOutput::create(temporary);
    if (!out) throw std::runtime_error(path + ": " + OIIO::geterror());
    OIIO::ImageSpec spec(image.width, image.height, channels,
                         png ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::FLOAT);
    spec.channelnames.assign(image.channel_names.begin(), image.channel_names.begin() + channels);
    if (png) spec.attribute("oiio:ColorSpace", "linear");
    if (channels == 4) spec.alpha_channel = 3;
    if (!out->open(temporary, spec)) throw std::runtime_error(path + ": " + out->geterror());
    // PNG takes a channel subset; write from a strided view of the buffer.
    const OIIO::stride_t xstride = OIIO::stride_t(image.channels * sizeof(float));
    const bool ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data(), xstride);
    const bool closed = out->close();
    if (!ok || !closed) throw std::runtime_error(path + ": " + out->geterror());
  });
}

Image read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw std::runtime_error(path + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<std::string> names(spec.channelnames.begin(), spec.channelnames.end());
  Image img(spec.width, spec.height, names);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data()))
    throw std::runtime_error(path + ": " + in->geterror());
  return img;
}

}  // namespace asperity
