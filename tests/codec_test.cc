// The codec layer (capture/video_codec.h, capture/image_codec.h) against
// OpenCV's videoio and imgcodecs, the reference it replaces: on every clip
// and image of the shared data the pixels, frame counts, frame rates and
// timestamps must be identical; the writers must round-trip (FFV1 exactly,
// MPEG-4 / MJPEG within the tolerance of OpenCV's own writer); bad input and
// failed writes give errors naming the file.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "padface/capture/image_codec.h"
#include "padface/capture/video_codec.h"
#include "test_support.h"

namespace padface::capture {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> FilesUnder(const std::string& root, const std::vector<std::string>& exts) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (std::find(exts.begin(), exts.end(), ext) != exts.end()) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  cv::Mat diff;
  cv::absdiff(a.reshape(1), b.reshape(1), diff);
  return cv::countNonZero(diff) == 0;
}

TEST(CodecVsOpenCv, EveryClipDecodesToTheSameFramesCountsRatesAndTimes) {
  PADFACE_REQUIRE_DATA_PATH(videos, "videos");
  const auto clips = FilesUnder(videos, {".mp4", ".mov", ".flv", ".avi", ".mkv", ".webm"});
  ASSERT_GE(clips.size(), 16u) << "the shared data holds 16 clips (CREMA-D FLV, mp4, mov)";
  int total_frames = 0;
  for (const std::string& path : clips) {
    SCOPED_TRACE(path);
    cv::VideoCapture ref(path, cv::CAP_FFMPEG);
    ASSERT_TRUE(ref.isOpened());
    auto opened = VideoReader::Open(path);
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    VideoReader& ours = **opened;
    EXPECT_EQ(ours.Width(), ref.get(cv::CAP_PROP_FRAME_WIDTH));
    EXPECT_EQ(ours.Height(), ref.get(cv::CAP_PROP_FRAME_HEIGHT));
    EXPECT_EQ(ours.Fps(), ref.get(cv::CAP_PROP_FPS));
    EXPECT_EQ(ours.FrameCount(), ref.get(cv::CAP_PROP_FRAME_COUNT));
    int frames = 0;
    for (;;) {
      cv::Mat a, b;
      const bool got_ref = ref.read(a) && !a.empty();
      const bool got_ours = ours.Read(&b);
      ASSERT_EQ(got_ours, got_ref) << "frame " << frames << ": one decoder ended early";
      if (!got_ref) break;
      ASSERT_TRUE(SamePixels(a, b)) << "frame " << frames << " differs";
      ASSERT_NEAR(ours.PositionMs(), ref.get(cv::CAP_PROP_POS_MSEC), 1e-9) << "frame " << frames;
      ++frames;
    }
    EXPECT_GT(frames, 0);
    total_frames += frames;
  }
  RecordProperty("frames_compared", total_frames);
}

TEST(CodecVsOpenCv, EveryImageDecodesToTheSamePixels) {
  PADFACE_REQUIRE_DATA_PATH(jaffe, "jaffe");
  PADFACE_REQUIRE_DATA_PATH(faces, "faces");
  PADFACE_REQUIRE_DATA_PATH(landmarks, "landmarks");
  const std::vector<std::string> exts = {".tiff", ".tif", ".jpg", ".jpeg", ".png", ".ppm",
                                         ".pgm", ".bmp"};
  int n = 0, tiffs = 0, jpegs = 0, pngs = 0;
  for (const std::string& root : {jaffe, faces, landmarks}) {
    for (const std::string& path : FilesUnder(root, exts)) {
      SCOPED_TRACE(path);
      const cv::Mat ref = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
      ASSERT_FALSE(ref.empty());
      auto ours = DecodeImageFile(path);
      ASSERT_TRUE(ours.ok()) << ours.error().message;
      ASSERT_TRUE(SamePixels(ref, *ours))
          << "OpenCV " << ref.cols << "x" << ref.rows << " type " << ref.type() << ", ours "
          << ours->cols << "x" << ours->rows << " type " << ours->type();
      ++n;
      const std::string ext = fs::path(path).extension().string();
      tiffs += ext == ".tiff", jpegs += ext == ".jpg", pngs += ext == ".png";
    }
  }
  EXPECT_GE(tiffs, 213) << "JAFFE's 213 TIFFs";
  EXPECT_GT(jpegs, 0);
  EXPECT_GT(pngs, 0);
  RecordProperty("images_compared", n);
}

}  // namespace
}  // namespace padface::capture

namespace padface::capture {
namespace {

std::string WriteTemp(const std::string& name, const std::string& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(ImageCodec, RefusesWhatItDoesNotReadNamingTheFileAndTheFormats) {
  const std::string gif = WriteTemp("padface_codec_test.gif", "GIF89a\x01\x00\x01\x00\x00\x00\x00;");
  auto r = DecodeImageFile(gif);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(gif), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("formats read: PNG, JPEG, TIFF"), std::string::npos)
      << r.error().message;
  std::filesystem::remove(gif);
}

TEST(ImageCodec, TruncatedFilesAreErrorsNotCrashes) {
  cv::Mat img(40, 60, CV_8UC3);
  cv::randu(img, 0, 255);
  std::vector<uchar> png, jpg;
  ASSERT_TRUE(cv::imencode(".png", img, png));
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
  {
    const std::string half(png.begin(), png.begin() + png.size() / 2);
    auto r = DecodeImage(half, "half.png");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("half.png"), std::string::npos) << r.error().message;
  }
  {
    // libjpeg pads a truncated JPEG file with grey and warns; cv::imread
    // returns that image, and so do we.
    const std::string half(jpg.begin(), jpg.begin() + jpg.size() / 2);
    const std::string path = WriteTemp("padface_codec_half.jpg", half);
    const cv::Mat ref = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    auto r = DecodeImageFile(path);
    std::filesystem::remove(path);
    ASSERT_EQ(r.ok(), !ref.empty());
    if (r.ok()) EXPECT_TRUE(SamePixels(ref, *r));
  }
  auto missing = DecodeImageFile("/no/such/image.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/no/such/image.png"), std::string::npos);
}

// A header claiming more pixels than the limit (kMaxImagePixels) is refused
// before the image is allocated, in every decoder, whatever calls it: a
// 140-byte TIFF claiming 65270 x 25634 asked for 6.7 GB before (found by the
// frame_source fuzz target, which the size peek of ReadImageBgr did not
// cover for TIFF); a PNG and a JPEG header claiming 20000 x 20000 too.
std::string TiffClaiming(uint32_t w, uint32_t h) {
  std::string t("II*\0", 4);
  const auto u16 = [&](uint16_t v) { t += static_cast<char>(v & 0xff); t += static_cast<char>(v >> 8); };
  const auto u32 = [&](uint32_t v) { for (int k = 0; k < 4; ++k) t += static_cast<char>((v >> (8 * k)) & 0xff); };
  u32(8);  // the first directory
  const uint16_t tags[][2] = {{256, 4}, {257, 4}, {258, 3}, {259, 3}, {262, 3}, {273, 4}, {277, 3}, {278, 4}, {279, 4}};
  const uint32_t values[] = {w, h, 8, 1, 1, 200, 1, h, 16};
  u16(9);
  for (int i = 0; i < 9; ++i) {
    u16(tags[i][0]);
    u16(tags[i][1]);
    u32(1);
    if (tags[i][1] == 3) {
      u16(static_cast<uint16_t>(values[i]));
      u16(0);
    } else {
      u32(values[i]);
    }
  }
  u32(0);
  t.resize(216, '\0');
  return t;
}

TEST(ImageCodec, AHeaderOverThePixelLimitIsRefusedBeforeAllocating) {
  auto tiff = DecodeImage(TiffClaiming(65270, 25634), "huge.tif");
  ASSERT_FALSE(tiff.ok());
  EXPECT_NE(tiff.error().message.find("huge.tif: the image is 65270x25634 pixels, over the limit"),
            std::string::npos) << tiff.error().message;
  auto small = DecodeImage(TiffClaiming(3, 2), "small.tif");  // the same header, 3 x 2: read
  ASSERT_TRUE(small.ok()) << small.error().message;
  EXPECT_EQ(small->cols, 3);
  EXPECT_EQ(small->rows, 2);
  // PNG and JPEG: a real small file whose header is rewritten to 20000 x 20000.
  cv::Mat img(8, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<uchar> png, jpg;
  ASSERT_TRUE(cv::imencode(".png", img, png));
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
  std::string p(png.begin(), png.end());
  for (int k = 0; k < 2; ++k) {  // IHDR width and height, big-endian at 16 and 20
    const uint32_t v = 20000;
    for (int b = 0; b < 4; ++b) p[16 + 4 * k + b] = static_cast<char>((v >> (24 - 8 * b)) & 0xff);
  }
  {  // the IHDR chunk's CRC over its type and data (bytes 12..28), at 29
    uint32_t crc = 0xffffffffu;
    for (size_t i = 12; i < 29; ++i) {
      crc ^= static_cast<uint8_t>(p[i]);
      for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    crc ^= 0xffffffffu;
    for (int b = 0; b < 4; ++b) p[29 + b] = static_cast<char>((crc >> (24 - 8 * b)) & 0xff);
  }
  auto rp = DecodeImage(p, "huge.png");
  ASSERT_FALSE(rp.ok());
  EXPECT_NE(rp.error().message.find("huge.png: the image is 20000x20000 pixels, over the limit"),
            std::string::npos) << rp.error().message;
  std::string j(jpg.begin(), jpg.end());
  const size_t sof = j.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  for (size_t at : {sof + 5, sof + 7}) {  // SOF0: height then width, big-endian
    j[at] = static_cast<char>(20000 >> 8);
    j[at + 1] = static_cast<char>(20000 & 0xff);
  }
  auto rj = DecodeImage(j, "huge.jpg");
  ASSERT_FALSE(rj.ok());
  EXPECT_NE(rj.error().message.find("huge.jpg: the image is 20000x20000 pixels, over the limit"),
            std::string::npos) << rj.error().message;
}

TEST(VideoCodec, ANonVideoIsAnErrorNamingTheFile) {
  const std::string path = WriteTemp("padface_codec_test.mp4", std::string(4096, 'x'));
  auto r = VideoReader::Open(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace padface::capture

namespace padface::capture {
namespace {

// Frames with structure (gradients, edges, a moving disc) and some noise.
std::vector<cv::Mat> TestFrames(int n, int w, int h) {
  std::vector<cv::Mat> out;
  cv::RNG rng(7);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        m.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x * 255 / w), uchar(y * 255 / h), uchar((x + y + 4 * i) % 256));
    cv::circle(m, {20 + 5 * i, h / 2}, 18, {30, 200, 90}, -1);
    cv::Mat noise(h, w, CV_8UC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 12);
    m += noise;
    out.push_back(m);
  }
  return out;
}

std::vector<cv::Mat> DecodeWithOpenCv(const std::string& path) {
  std::vector<cv::Mat> out;
  cv::VideoCapture cap(path, cv::CAP_FFMPEG);
  cv::Mat f;
  while (cap.read(f) && !f.empty()) out.push_back(f.clone());
  return out;
}

double Psnr(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
  double mse = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    cv::Mat d;
    cv::absdiff(a[i], b[i], d);
    d.convertTo(d, CV_64F);
    mse += cv::mean(d.mul(d))[0];
  }
  mse /= double(a.size());
  return 10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-12));
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("padface_codec_" + name)).string();
}

TEST(VideoWriterCodec, Ffv1RoundTripsExactlyAndOpenCvReadsTheSameFrames) {
  const auto frames = TestFrames(20, 160, 120);
  const std::string path = TempPath("rt.mkv");
  auto w = VideoWriter::Open(path, VideoCodec::kFfv1, 25.0, 160, 120);
  ASSERT_TRUE(w.ok()) << w.error().message;
  for (const cv::Mat& f : frames) ASSERT_TRUE((*w)->Write(f).ok());
  ASSERT_TRUE((*w)->Close().ok());
  auto r = VideoReader::Open(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto ref = DecodeWithOpenCv(path);
  ASSERT_EQ(ref.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    cv::Mat f;
    ASSERT_TRUE((*r)->Read(&f));
    EXPECT_TRUE(SamePixels(f, frames[i])) << "frame " << i;
    EXPECT_TRUE(SamePixels(ref[i], frames[i])) << "frame " << i;
  }
  cv::Mat extra;
  EXPECT_FALSE((*r)->Read(&extra));
  std::filesystem::remove(path);
}

// The lossy writers against OpenCV's with the same settings: the decoded
// frames of both files, and their quality against the input.
void CompareLossyWriter(VideoCodec codec, const std::string& ext, int fourcc) {
  const auto frames = TestFrames(30, 160, 120);
  const std::string ours = TempPath("ours" + ext), theirs = TempPath("theirs" + ext);
  {
    auto w = VideoWriter::Open(ours, codec, 25.0, 160, 120);
    ASSERT_TRUE(w.ok()) << w.error().message;
    for (const cv::Mat& f : frames) ASSERT_TRUE((*w)->Write(f).ok());
    ASSERT_TRUE((*w)->Close().ok());
    cv::VideoWriter v(theirs, cv::CAP_FFMPEG, fourcc, 25.0, cv::Size(160, 120), true);
    ASSERT_TRUE(v.isOpened());
    for (const cv::Mat& f : frames) v.write(f);
  }
  const auto a = DecodeWithOpenCv(ours), b = DecodeWithOpenCv(theirs);
  ASSERT_EQ(a.size(), frames.size());
  ASSERT_EQ(b.size(), frames.size());
  const double psnr_ours = Psnr(a, frames), psnr_theirs = Psnr(b, frames);
  int identical = 0;
  for (size_t i = 0; i < a.size(); ++i) identical += SamePixels(a[i], b[i]);
  ::testing::Test::RecordProperty("psnr_ours_db", std::to_string(psnr_ours));
  ::testing::Test::RecordProperty("psnr_opencv_db", std::to_string(psnr_theirs));
  ::testing::Test::RecordProperty("frames_identical_to_opencv", identical);
  EXPECT_GT(psnr_ours, 25.0);
  EXPECT_NEAR(psnr_ours, psnr_theirs, 0.5);
  std::filesystem::remove(ours);
  std::filesystem::remove(theirs);
}

TEST(VideoWriterCodec, Mpeg4MatchesOpenCvsWriter) {
  CompareLossyWriter(VideoCodec::kMpeg4, ".mp4", cv::VideoWriter::fourcc('m', 'p', '4', 'v'));
}
TEST(VideoWriterCodec, MjpegMatchesOpenCvsWriter) {
  CompareLossyWriter(VideoCodec::kMjpeg, ".avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
}

TEST(VideoWriterCodec, AFullDiskIsAnError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string link = TempPath("full.mkv");
  std::filesystem::remove(link);
  std::filesystem::create_symlink("/dev/full", link);
  const auto frames = TestFrames(5, 160, 120);
  Status failed = Status::Ok();
  auto w = VideoWriter::Open(link, VideoCodec::kFfv1, 25.0, 160, 120);
  if (!w.ok()) {
    failed = w.error();
  } else {
    for (const cv::Mat& f : frames)
      if (Status st = (*w)->Write(f); !st && failed) failed = st;
    if (Status st = (*w)->Close(); !st && failed) failed = st;
  }
  std::filesystem::remove(link);
  ASSERT_FALSE(failed.ok()) << "writing to /dev/full must fail";
  EXPECT_NE(failed.error().message.find(link), std::string::npos) << failed.error().message;
}

TEST(ImageCodecEncode, PngAndJpegDecodeAsOpenCvsEncodersOutput) {
  const cv::Mat img = TestFrames(1, 97, 61)[0];
  auto png = EncodePng(img, 6);
  ASSERT_TRUE(png.ok());
  std::vector<uchar> ref_png;
  ASSERT_TRUE(cv::imencode(".png", img, ref_png, {cv::IMWRITE_PNG_COMPRESSION, 6}));
  EXPECT_TRUE(SamePixels(cv::imdecode(*png, cv::IMREAD_UNCHANGED), img));
  RecordProperty("png_bytes_identical_to_opencv", *png == std::vector<uint8_t>(ref_png.begin(), ref_png.end()));
  auto jpg = EncodeJpeg(img, 88);
  ASSERT_TRUE(jpg.ok());
  std::vector<uchar> ref_jpg;
  ASSERT_TRUE(cv::imencode(".jpg", img, ref_jpg, {cv::IMWRITE_JPEG_QUALITY, 88}));
  EXPECT_TRUE(SamePixels(cv::imdecode(*jpg, cv::IMREAD_COLOR), cv::imdecode(ref_jpg, cv::IMREAD_COLOR)));
  RecordProperty("jpeg_bytes_identical_to_opencv", *jpg == std::vector<uint8_t>(ref_jpg.begin(), ref_jpg.end()));
  // Our decoder reads both as OpenCV does.
  auto back = DecodeImage(std::string(jpg->begin(), jpg->end()), "q88.jpg");
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(SamePixels(*back, cv::imdecode(*jpg, cv::IMREAD_ANYCOLOR)));
  EXPECT_FALSE(EncodePng(cv::Mat(), 6).ok());
  EXPECT_FALSE(EncodeJpeg(img, 0).ok());
}

}  // namespace
}  // namespace padface::capture
