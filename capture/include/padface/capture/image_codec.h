#pragma once
// Still images read and written with libpng, libjpeg and libtiff directly,
// without OpenCV's imgcodecs (which loads GDAL, gdcm, OpenEXR, ... at every
// start of a process).
//
// WHAT THIS REPRESENTS: DecodeImage gives what OpenCV 4.6's
// cv::imread(path, IMREAD_ANYDEPTH | IMREAD_ANYCOLOR) gives for the formats
// it reads: the image's own depth (8 or 16 bit) and channels (1 grey, 3 BGR,
// 4 BGRA), the EXIF orientation of a JPEG applied. Formats: PNG, JPEG, TIFF
// (8-bit through libtiff's RGBA interface as OpenCV does, 16-bit grey/RGB
// strips), PGM/PPM (binary, P5/P6) and BMP (uncompressed 24/32-bit). Anything
// else is refused with a message naming the file and the formats read.
// tests/codec_test.cc checks the pixels against OpenCV on the shared data.
// The encoders write PNG (libpng, zlib level as given) and baseline JPEG
// (libjpeg, 4:2:0, the given quality) as cv::imencode does.
//
// THREAD SAFETY: free functions without shared state; safe on any thread.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "padface/core/status.h"

namespace padface::capture {

// The decoded-pixel limit (kMaxImagePixels, kMaxImageSide of
// frame_source.h): fails, naming `what` ("x.png: the image") and the size,
// when width x height is over it. Every decoder below checks it on the
// header's size before allocating the image.
Status CheckImagePixels(long width, long height, const std::string& what);

// `bytes` is the whole file; `name` only names it in errors.
Expected<cv::Mat> DecodeImage(std::string_view bytes, const std::string& name);
// Reads and decodes `path`.
Expected<cv::Mat> DecodeImageFile(const std::string& path);
// A JPEG (e.g. one MJPEG camera frame) straight to 8-bit BGR, as
// cv::imdecode(..., IMREAD_COLOR).
Expected<cv::Mat> DecodeJpegBgr(const uint8_t* data, size_t size);

// Requires: 8-bit, 1 (grey), 3 (BGR) or 4 (BGRA) channels; compression 0-9.
Expected<std::vector<uint8_t>> EncodePng(const cv::Mat& image, int compression);
// Requires: 8-bit, 1 or 3 (BGR) channels; quality 1-100.
Expected<std::vector<uint8_t>> EncodeJpeg(const cv::Mat& image, int quality);

}  // namespace padface::capture
