// Fuzz target: image and video headers through the frame source. The bytes
// are written to a file (named .png when they start like an image: PNG,
// JPEG, BMP, PNM or TIFF, which the image codec reads by their magic with its
// pixel limit; else .mkv, opened by FFmpeg) and up to 3 frames are decoded.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "padface/capture/frame_source.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const bool image = bytes.substr(0, 4) == "\x89PNG" || bytes.substr(0, 2) == "\xFF\xD8" ||
                     bytes.substr(0, 2) == "BM" || (bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6') ||
                     bytes.substr(0, 4) == std::string_view("II*\0", 4) ||
                     bytes.substr(0, 4) == std::string_view("MM\0*", 4);
  const std::string path =
      "/tmp/padface_fuzz_" + std::to_string(::getpid()) + (image ? ".png" : ".mkv");
  (void)padface::capture::PeekImageSize(bytes);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  auto source = padface::capture::OpenFrameSource(path);
  if (source) {
    for (int i = 0; i < 3; ++i) {
      auto next = (*source)->Next();
      if (!next || !next->has_value()) break;
    }
  }
  std::remove(path.c_str());
  return 0;
}
