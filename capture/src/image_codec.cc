// Still images through libpng, libjpeg and libtiff (see image_codec.h). Each
// decoder sets up its library the way OpenCV 4.6's imgcodecs does for
// imread(IMREAD_ANYDEPTH | IMREAD_ANYCOLOR), so that the pixels are the same.
#include "padface/capture/image_codec.h"

#include "padface/capture/frame_source.h"

#include "pnm_header.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>

#include <jpeglib.h>
#include <png.h>
#include <tiffio.h>

namespace padface::capture {

Status CheckImagePixels(long width, long height, const std::string& what) {
  if (width > kMaxImageSide || height > kMaxImageSide ||
      (width > 0 && height > kMaxImagePixels / width)) {
    return Error{what + " is " + std::to_string(width) + "x" + std::to_string(height) +
                 " pixels, over the limit of " + std::to_string(kMaxImagePixels / 1000000) +
                 " megapixels (" + std::to_string(kMaxImageSide) +
                 " per side); refused before decoding"};
  }
  return Status::Ok();
}

namespace {

const char kFormatsRead[] =
    "formats read: PNG, JPEG, TIFF (8-bit), binary PGM/PPM (P5/P6, 8-bit), BMP (24-bit "
    "uncompressed)";

Error Unsupported(const std::string& name, const std::string& what) {
  return Error{name + ": " + what + " (" + kFormatsRead + ")"};
}

// ---------------------------------------------------------------- EXIF ----
// The orientation (tag 0x0112) of IFD0 in a TIFF-structured EXIF block, 1 when
// absent or unreadable (OpenCV's ExifReader on the first APP1 segment).
int ExifOrientation(const uint8_t* d, size_t n) {
  if (n < 8) return 1;
  bool le;
  if (d[0] == 'I' && d[1] == 'I') le = true;
  else if (d[0] == 'M' && d[1] == 'M') le = false;
  else return 1;
  auto u16 = [&](size_t i) -> uint32_t {
    return le ? uint32_t(d[i]) | (uint32_t(d[i + 1]) << 8) : (uint32_t(d[i]) << 8) | d[i + 1];
  };
  auto u32 = [&](size_t i) -> uint32_t {
    return le ? u16(i) | (u16(i + 2) << 16) : (u16(i) << 16) | u16(i + 2);
  };
  const size_t ifd = u32(4);
  if (ifd + 2 > n) return 1;
  const size_t count = u16(ifd);
  for (size_t k = 0; k < count; ++k) {
    const size_t e = ifd + 2 + 12 * k;
    if (e + 12 > n) break;
    if (u16(e) == 0x0112) {
      const uint32_t v = u16(e + 8);
      return v >= 1 && v <= 8 ? static_cast<int>(v) : 1;
    }
  }
  return 1;
}

// OpenCV's ApplyExifOrientation.
void ApplyOrientation(int orientation, cv::Mat& img) {
  switch (orientation) {
    case 2: cv::flip(img, img, 1); break;
    case 3: cv::flip(img, img, -1); break;
    case 4: cv::flip(img, img, 0); break;
    case 5: cv::transpose(img, img); break;
    case 6: cv::transpose(img, img); cv::flip(img, img, 1); break;
    case 7: cv::transpose(img, img); cv::flip(img, img, -1); break;
    case 8: cv::transpose(img, img); cv::flip(img, img, 0); break;
    default: break;
  }
}

// ---------------------------------------------------------------- JPEG ----
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {0};
};
void JpegErrorExit(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}
void JpegSilence(j_common_ptr, int) {}

// `force_bgr`: cv::imdecode(IMREAD_COLOR), else the file's own channels.
Expected<cv::Mat> DecodeJpeg(const uint8_t* data, size_t size, const std::string& name,
                             bool force_bgr) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = JpegErrorExit;
  err.mgr.emit_message = JpegSilence;
  cv::Mat img;  // constructed before setjmp: nothing with a destructor is created after it
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return Error{name + ": cannot decode the JPEG: " + err.message};
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, data, static_cast<unsigned long>(size));
  jpeg_save_markers(&cinfo, JPEG_APP0 + 1, 0xffff);
  jpeg_read_header(&cinfo, TRUE);
  // The pixel limit before libjpeg allocates for the image (the temporary
  // Status is gone before the next libjpeg call can long-jump).
  if (!CheckImagePixels(cinfo.image_width, cinfo.image_height, name + ": the image").ok()) {
    const long iw = cinfo.image_width, ih = cinfo.image_height;
    jpeg_destroy_decompress(&cinfo);
    return CheckImagePixels(iw, ih, name + ": the image").error();
  }
  int orientation = 1;
  for (jpeg_saved_marker_ptr m = cinfo.marker_list; m; m = m->next) {
    if (m->marker == JPEG_APP0 + 1) {  // the first APP1, as OpenCV (Exif header: 6 bytes)
      if (m->data_length > 6) orientation = ExifOrientation(m->data + 6, m->data_length - 6);
      break;
    }
  }
  const bool color = force_bgr || cinfo.num_components > 1;
  const bool cmyk = cinfo.num_components == 4;
  if (cmyk) {
    cinfo.out_color_space = JCS_CMYK;
    cinfo.out_color_components = 4;
  } else if (color) {
    cinfo.out_color_space = JCS_EXT_BGR;
    cinfo.out_color_components = 3;
  } else {
    cinfo.out_color_space = JCS_GRAYSCALE;
    cinfo.out_color_components = 1;
  }
  jpeg_start_decompress(&cinfo);
  const int w = static_cast<int>(cinfo.output_width), h = static_cast<int>(cinfo.output_height);
  img.create(h, w, CV_MAKETYPE(CV_8U, cmyk ? 4 : (color ? 3 : 1)));
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = img.ptr<uint8_t>(static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  if (cmyk) {
    // OpenCV's CMYK (Adobe, inverted) to BGR / grey: c = k * c / 255.
    cv::Mat out(h, w, CV_8UC(color ? 3 : 1));
    for (int y = 0; y < h; ++y) {
      const uint8_t* s = img.ptr<uint8_t>(y);
      uint8_t* o = out.ptr<uint8_t>(y);
      for (int x = 0; x < w; ++x, s += 4) {
        const int c = s[0], m = s[1], yy = s[2], k = s[3];
        const uint8_t b = static_cast<uint8_t>(k - ((255 - yy) * k >> 8));
        const uint8_t g = static_cast<uint8_t>(k - ((255 - m) * k >> 8));
        const uint8_t r = static_cast<uint8_t>(k - ((255 - c) * k >> 8));
        if (color) {
          o[3 * x] = b, o[3 * x + 1] = g, o[3 * x + 2] = r;
        } else {
          o[x] = static_cast<uint8_t>((b * 1868 + g * 9617 + r * 4899 + (1 << 13)) >> 14);
        }
      }
    }
    img = out;
  }
  ApplyOrientation(orientation, img);
  return img;
}

// ----------------------------------------------------------------- PNG ----
struct PngReadState {
  const uint8_t* data;
  size_t size;
  size_t at;
};
void PngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngReadState*>(png_get_io_ptr(png));
  if (s->at + n > s->size) png_error(png, "unexpected end of file");
  std::memcpy(out, s->data + s->at, n);
  s->at += n;
}
struct PngMessage {
  std::string text;
};
void PngErrorFn(png_structp png, png_const_charp msg) {
  static_cast<PngMessage*>(png_get_error_ptr(png))->text = msg;
  png_longjmp(png, 1);
}
void PngWarnFn(png_structp, png_const_charp) {}

Expected<cv::Mat> DecodePng(const uint8_t* data, size_t size, const std::string& name) {
  PngMessage message;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &message, PngErrorFn, PngWarnFn);
  if (!png) return Error{name + ": out of memory decoding the PNG"};
  png_infop info = png_create_info_struct(png);
  PngReadState state{data, size, 0};
  cv::Mat img;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return Error{name + ": cannot decode the PNG: " + message.text};
  }
  png_set_read_fn(png, &state, PngRead);
  png_read_info(png, info);
  png_uint_32 w = 0, h = 0;
  int bit_depth = 0, color_type = 0;
  png_get_IHDR(png, info, &w, &h, &bit_depth, &color_type, nullptr, nullptr, nullptr);
  if (!CheckImagePixels(static_cast<long>(w), static_cast<long>(h), name + ": the image").ok()) {
    png_destroy_read_struct(&png, &info, nullptr);
    return CheckImagePixels(static_cast<long>(w), static_cast<long>(h), name + ": the image").error();
  }
  const bool has_trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  int channels = 1;  // OpenCV's choice of the image type
  if (color_type == PNG_COLOR_TYPE_RGB || color_type == PNG_COLOR_TYPE_PALETTE)
    channels = has_trns ? 4 : 3;
  else if (color_type == PNG_COLOR_TYPE_GRAY_ALPHA || color_type == PNG_COLOR_TYPE_RGB_ALPHA)
    channels = 4;
  const bool sixteen = bit_depth == 16;
  if (sixteen) png_set_swap(png);  // little-endian host
  if (channels < 4) png_set_strip_alpha(png);
  else png_set_tRNS_to_alpha(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) == 0 && bit_depth < 8)
    png_set_expand_gray_1_2_4_to_8(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) && channels > 1) png_set_bgr(png);
  else if (channels > 1) png_set_gray_to_rgb(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  img.create(static_cast<int>(h), static_cast<int>(w), CV_MAKETYPE(sixteen ? CV_16U : CV_8U, channels));
  rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = img.ptr<uint8_t>(static_cast<int>(y));
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

// ---------------------------------------------------------------- TIFF ----
struct MemTiff {
  const uint8_t* data;
  toff_t size;
  toff_t at;
};
tsize_t MemRead(thandle_t h, tdata_t buf, tsize_t n) {
  auto* m = static_cast<MemTiff*>(h);
  const toff_t left = m->at < m->size ? m->size - m->at : 0;
  const toff_t k = std::min<toff_t>(left, static_cast<toff_t>(n));
  std::memcpy(buf, m->data + m->at, k);
  m->at += k;
  return static_cast<tsize_t>(k);
}
tsize_t MemWrite(thandle_t, tdata_t, tsize_t) { return 0; }
toff_t MemSeek(thandle_t h, toff_t off, int whence) {
  auto* m = static_cast<MemTiff*>(h);
  toff_t base = whence == SEEK_SET ? 0 : (whence == SEEK_CUR ? m->at : m->size);
  m->at = base + off;
  return m->at;
}
int MemClose(thandle_t) { return 0; }
toff_t MemSize(thandle_t h) { return static_cast<MemTiff*>(h)->size; }
int MemMap(thandle_t, tdata_t*, toff_t*) { return 0; }
void MemUnmap(thandle_t, tdata_t, toff_t) {}

thread_local std::string* tiff_error_sink = nullptr;
void TiffErrorHandler(const char* module, const char* fmt, va_list ap) {
  if (!tiff_error_sink) return;
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  *tiff_error_sink = std::string(module ? module : "libtiff") + ": " + buf;
}
void TiffWarningHandler(const char*, const char*, va_list) {}

Expected<cv::Mat> DecodeTiff(const uint8_t* data, size_t size, const std::string& name) {
  static const bool handlers = [] {
    TIFFSetErrorHandler(TiffErrorHandler);
    TIFFSetWarningHandler(TiffWarningHandler);
    return true;
  }();
  (void)handlers;
  std::string error;
  tiff_error_sink = &error;
  struct Reset {
    ~Reset() { tiff_error_sink = nullptr; }
  } reset;
  MemTiff mem{data, static_cast<toff_t>(size), 0};
  TIFF* tif = TIFFClientOpen(name.c_str(), "r", &mem, MemRead, MemWrite, MemSeek, MemClose, MemSize,
                             MemMap, MemUnmap);
  if (!tif) return Error{name + ": cannot decode the TIFF: " + error};
  struct Closer {
    TIFF* t;
    ~Closer() { TIFFClose(t); }
  } closer{tif};
  uint32_t w = 0, h = 0;
  uint16_t bpp = 8, spp = 1, photometric = 0, orientation = ORIENTATION_TOPLEFT, format = SAMPLEFORMAT_UINT;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
  if (!TIFFGetField(tif, TIFFTAG_BITSPERSAMPLE, &bpp)) bpp = 1;
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &photometric);
  TIFFGetFieldDefaulted(tif, TIFFTAG_ORIENTATION, &orientation);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
  if (bpp != 8 && bpp != 1)
    return Unsupported(name, "a " + std::to_string(bpp) + "-bit TIFF is not read");
  if (format != SAMPLEFORMAT_UINT) return Unsupported(name, "a TIFF of non-integer samples is not read");
  if (orientation != ORIENTATION_TOPLEFT)
    return Unsupported(name, "a TIFF with orientation " + std::to_string(orientation) +
                                 " (not top-left) is not read");
  char why[1024] = {0};
  if (!TIFFRGBAImageOK(tif, why)) return Unsupported(name, std::string("TIFF: ") + why);
  if (w == 0 || h == 0) return Error{name + ": the TIFF has no pixels"};
  if (Status st = CheckImagePixels(static_cast<long>(w), static_cast<long>(h), name + ": the image"); !st)
    return st.error();
  const bool gray = photometric == PHOTOMETRIC_MINISWHITE || photometric == PHOTOMETRIC_MINISBLACK;
  // OpenCV's image type: grey stays one channel, a palette becomes BGR, else
  // the file's samples per pixel.
  const int channels = gray ? 1 : (photometric == PHOTOMETRIC_PALETTE ? 3 : (spp >= 4 ? 4 : 3));
  std::vector<uint32_t> raster(static_cast<size_t>(w) * h);
  if (!TIFFReadRGBAImageOriented(tif, w, h, raster.data(), ORIENTATION_TOPLEFT, 0))
    return Error{name + ": cannot decode the TIFF: " + error};
  cv::Mat img(static_cast<int>(h), static_cast<int>(w), CV_MAKETYPE(CV_8U, channels));
  for (uint32_t y = 0; y < h; ++y) {
    const uint32_t* s = raster.data() + static_cast<size_t>(y) * w;
    uint8_t* o = img.ptr<uint8_t>(static_cast<int>(y));
    for (uint32_t x = 0; x < w; ++x) {
      const uint32_t p = s[x];
      const uint8_t r = TIFFGetR(p), g = TIFFGetG(p), b = TIFFGetB(p), a = TIFFGetA(p);
      if (channels == 1) {
        o[x] = static_cast<uint8_t>((b * 1868 + g * 9617 + r * 4899 + (1 << 13)) >> 14);
      } else {
        o[channels * x] = b, o[channels * x + 1] = g, o[channels * x + 2] = r;
        if (channels == 4) o[4 * x + 3] = a;
      }
    }
  }
  return img;
}

// ------------------------------------------------------------- PNM, BMP ----
Expected<cv::Mat> DecodePnm(std::string_view b, const std::string& name) {
  if (b[1] != '5' && b[1] != '6')
    return Unsupported(name, std::string("a P") + b[1] + " Netpbm file is not read");
  size_t i = 2;
  long v[3] = {0, 0, 0};
  for (long& value : v) {
    internal::SkipPnmSpaceAndComments(b, &i);
    if (i >= b.size() || !std::isdigit(static_cast<unsigned char>(b[i])))
      return Error{name + ": malformed Netpbm header"};
    while (i < b.size() && std::isdigit(static_cast<unsigned char>(b[i]))) {
      if (value > 100000000L) return Error{name + ": malformed Netpbm header"};
      value = value * 10 + (b[i++] - '0');
    }
  }
  if (v[2] != 255) return Unsupported(name, "a Netpbm file with maxval " + std::to_string(v[2]) + " is not read");
  ++i;  // the single whitespace after maxval
  const int cn = b[1] == '6' ? 3 : 1;
  const size_t need = static_cast<size_t>(v[0]) * v[1] * cn;
  if (v[0] <= 0 || v[1] <= 0 || i + need > b.size()) return Error{name + ": truncated Netpbm file"};
  cv::Mat img(static_cast<int>(v[1]), static_cast<int>(v[0]), CV_MAKETYPE(CV_8U, cn));
  std::memcpy(img.data, b.data() + i, need);
  if (cn == 3) {
    for (int y = 0; y < img.rows; ++y) {
      uint8_t* p = img.ptr<uint8_t>(y);
      for (int x = 0; x < img.cols; ++x) std::swap(p[3 * x], p[3 * x + 2]);  // RGB to BGR
    }
  }
  return img;
}

Expected<cv::Mat> DecodeBmp(std::string_view b, const std::string& name) {
  auto le = [&](size_t at, int n) {
    uint32_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | uint8_t(b[at + k]);
    return v;
  };
  if (b.size() < 54) return Error{name + ": truncated BMP"};
  const uint32_t offset = le(10, 4);
  const int32_t w = static_cast<int32_t>(le(18, 4)), hs = static_cast<int32_t>(le(22, 4));
  const uint32_t bpp = le(28, 2), compression = le(30, 4);
  if (bpp != 24 || compression != 0)
    return Unsupported(name, "a " + std::to_string(bpp) + "-bit or compressed BMP is not read");
  const int h = hs < 0 ? -hs : hs;
  const size_t stride = (static_cast<size_t>(w) * 3 + 3) & ~size_t(3);
  if (w <= 0 || h <= 0 || offset + stride * h > b.size()) return Error{name + ": truncated BMP"};
  cv::Mat img(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    const int src = hs < 0 ? y : h - 1 - y;  // bottom-up unless the height is negative
    std::memcpy(img.ptr<uint8_t>(y), b.data() + offset + stride * src, static_cast<size_t>(w) * 3);
  }
  return img;
}

// ------------------------------------------------------------ encoders ----
void PngWrite(png_structp png, png_bytep in, png_size_t n) {
  auto* out = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), in, in + n);
}
void PngFlush(png_structp) {}

}  // namespace

Expected<cv::Mat> DecodeImage(std::string_view b, const std::string& name) {
  const auto* u = reinterpret_cast<const uint8_t*>(b.data());
  if (b.size() >= 8 && b.substr(0, 8) == "\x89PNG\r\n\x1a\n") return DecodePng(u, b.size(), name);
  if (b.size() >= 3 && u[0] == 0xFF && u[1] == 0xD8 && u[2] == 0xFF)
    return DecodeJpeg(u, b.size(), name, false);
  if (b.size() >= 4 && (b.substr(0, 4) == std::string_view("II*\0", 4) || b.substr(0, 4) == std::string_view("MM\0*", 4)))
    return DecodeTiff(u, b.size(), name);
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '7') return DecodePnm(b, name);
  if (b.size() >= 2 && b.substr(0, 2) == "BM") return DecodeBmp(b, name);
  return Unsupported(name, "not an image in a format padface reads");
}

Expected<cv::Mat> DecodeImageFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the image file"};
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return Error{path + ": cannot read the image file"};
  const std::string bytes = s.str();
  if (bytes.empty()) return Error{path + ": the image file is empty"};
  return DecodeImage(bytes, path);
}

Expected<cv::Mat> DecodeJpegBgr(const uint8_t* data, size_t size) {
  return DecodeJpeg(data, size, "JPEG frame", true);
}

Expected<std::vector<uint8_t>> EncodePng(const cv::Mat& image, int compression) {
  if (image.empty() || image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    return Error{"EncodePng: need a non-empty 8-bit grey, BGR or BGRA image"};
  if (compression < 0 || compression > 9) return Error{"EncodePng: compression must be 0-9"};
  std::vector<uint8_t> out;
  PngMessage message;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &message, PngErrorFn, PngWarnFn);
  if (!png) return Error{"EncodePng: out of memory"};
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<size_t>(image.rows));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return Error{"PNG encoding failed: " + message.text};
  }
  png_set_write_fn(png, &out, PngWrite, PngFlush);
  png_set_compression_level(png, compression);
  png_set_compression_strategy(png, 0 /* Z_DEFAULT_STRATEGY */);
  const int cn = image.channels();
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), 8,
               cn == 1 ? PNG_COLOR_TYPE_GRAY : (cn == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA),
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_bgr(png);
  for (int y = 0; y < image.rows; ++y) rows[static_cast<size_t>(y)] = const_cast<png_bytep>(image.ptr<uint8_t>(y));
  png_write_image(png, rows.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return out;
}

Expected<std::vector<uint8_t>> EncodeJpeg(const cv::Mat& image, int quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return Error{"EncodeJpeg: need a non-empty 8-bit grey or BGR image"};
  if (quality < 1 || quality > 100) return Error{"EncodeJpeg: quality must be 1-100"};
  jpeg_compress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = JpegErrorExit;
  err.mgr.emit_message = JpegSilence;
  unsigned char* mem = nullptr;
  unsigned long mem_size = 0;
  std::vector<uint8_t> out;
  std::vector<uint8_t> rgb(static_cast<size_t>(image.cols) * 3);
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::free(mem);
    return Error{std::string("JPEG encoding failed: ") + err.message};
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &mem, &mem_size);
  cinfo.image_width = static_cast<JDIMENSION>(image.cols);
  cinfo.image_height = static_cast<JDIMENSION>(image.rows);
  const bool color = image.channels() == 3;
  cinfo.input_components = color ? 3 : 1;
  cinfo.in_color_space = color ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* p = image.ptr<uint8_t>(y);
    JSAMPROW row;
    if (color) {  // BGR to RGB, as OpenCV hands libjpeg RGB rows
      for (int x = 0; x < image.cols; ++x) {
        rgb[3 * x] = p[3 * x + 2], rgb[3 * x + 1] = p[3 * x + 1], rgb[3 * x + 2] = p[3 * x];
      }
      row = rgb.data();
    } else {
      row = const_cast<JSAMPROW>(p);
    }
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  out.assign(mem, mem + mem_size);
  jpeg_destroy_compress(&cinfo);
  std::free(mem);
  return out;
}

}  // namespace padface::capture
