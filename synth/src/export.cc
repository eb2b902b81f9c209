// PNG, contact-sheet and video export.
#include "padface/synth/export.h"

#include <opencv2/imgproc.hpp>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>

#include "padface/capture/image_codec.h"
#include "padface/capture/video_check.h"
#include "padface/capture/video_codec.h"

namespace padface::synth {

using capture::VerifyVideoFile;

Status WritePng(const std::string& path, const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return Error{"WritePng: need a non-empty BGR8 image"};
  auto buf = capture::EncodePng(bgr, 6);
  if (!buf) return Error{path + ": " + buf.error().message};
  return WriteFileAtomic(path, std::string(buf->begin(), buf->end()));
}

Expected<cv::Mat> ComposeSheet(const std::vector<SheetCell>& cells, int columns,
                               const std::string& heading) {
  if (cells.empty()) return Error{"ComposeSheet: no cells"};
  if (columns < 1) return Error{"ComposeSheet: columns must be >= 1"};
  const cv::Size cell = cells[0].image.size();
  for (const SheetCell& c : cells)
    if (c.image.size() != cell || c.image.type() != CV_8UC3)
      return Error{"ComposeSheet: cells must be BGR8 images of one size"};
  const int rows = (static_cast<int>(cells.size()) + columns - 1) / columns;
  const int text_h = 46, head_h = heading.empty() ? 0 : 40, pad = 6;
  cv::Mat sheet(head_h + rows * (cell.height + text_h + pad) + pad,
                columns * (cell.width + pad) + pad, CV_8UC3, cv::Scalar(250, 250, 250));
  if (!heading.empty()) {
    double scale = 0.75;
    int base = 0;
    const cv::Size ts = cv::getTextSize(heading, cv::FONT_HERSHEY_SIMPLEX, scale, 2, &base);
    if (ts.width > sheet.cols - 2 * pad - 8) scale *= static_cast<double>(sheet.cols - 2 * pad - 8) / ts.width;
    cv::putText(sheet, heading, cv::Point(pad + 4, 28), cv::FONT_HERSHEY_SIMPLEX, scale,
                cv::Scalar(30, 30, 30), 2, cv::LINE_AA);
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    const int x = pad + c * (cell.width + pad), y = head_h + pad + r * (cell.height + text_h + pad);
    cells[i].image.copyTo(sheet(cv::Rect(x, y, cell.width, cell.height)));
    auto centred = [&](const std::string& s, int yy, double scale, int thick) {
      int base = 0;
      cv::Size ts = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &base);
      if (ts.width > cell.width - 4) {  // shrink to fit the cell
        scale *= static_cast<double>(cell.width - 4) / ts.width;
        ts = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thick, &base);
      }
      cv::putText(sheet, s, cv::Point(x + (cell.width - ts.width) / 2, yy),
                  cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(25, 25, 25), thick, cv::LINE_AA);
    };
    centred(cells[i].title, y + cell.height + 19, 0.6, 2);
    centred(cells[i].subtitle, y + cell.height + 39, 0.45, 1);
  }
  return sheet;
}

Expected<VideoExporter> VideoExporter::Open(const std::string& path, int width, int height,
                                            double fps) {
  if (width < 16 || height < 16) return Error{"video size must be at least 16x16"};
  if (!(fps > 0 && fps <= 240)) return Error{"video fps must be in (0, 240]"};
  const std::string ext = std::filesystem::path(path).extension().string();
  capture::VideoCodec codec;
  if (ext == ".mp4" || ext == ".m4v" || ext == ".mov") codec = capture::VideoCodec::kMpeg4;
  else if (ext == ".avi") codec = capture::VideoCodec::kMjpeg;
  else return Error{"unsupported video extension '" + ext + "' (use .mp4 or .avi)"};
  auto out = AtomicOutput::Begin(path);
  if (!out) return out.error();
  VideoExporter v;
  v.output_ = std::make_unique<AtomicOutput>(std::move(*out));
  auto writer = capture::VideoWriter::Open(v.output_->write_path(), codec, fps, width, height);
  if (!writer) return Error{path + ": cannot open a video writer: " + writer.error().message};
  v.writer_ = std::move(*writer);
  v.path_ = path;
  v.width_ = width;
  v.height_ = height;
  return v;
}

Status VideoExporter::Add(const cv::Mat& bgr) {
  if (!writer_) return Error{"video " + path_ + " is closed"};
  if (bgr.cols != width_ || bgr.rows != height_ || bgr.type() != CV_8UC3)
    return Error{"video frame must be BGR8 " + std::to_string(width_) + "x" + std::to_string(height_)};
  if (Status st = writer_->Write(bgr); !st) return st;
  ++frames_;
  return Status::Ok();
}

Status VideoExporter::Close() {
  if (!writer_) return Status::Ok();
  const Status closed = writer_->Close();
  writer_.reset();
  if (!closed) {
    output_->Abort();
    return closed;
  }
  struct stat st;
  const bool regular =
      ::stat(output_->write_path().c_str(), &st) == 0 && S_ISREG(st.st_mode);
  if (regular) {
    if (Status s = VerifyVideoFile(output_->write_path(), path_, frames_); !s) {
      output_->Abort();
      return s;
    }
  }
  return output_->Commit();
}

}  // namespace padface::synth
