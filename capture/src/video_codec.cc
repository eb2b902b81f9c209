// Video files through FFmpeg directly (see video_codec.h). The reader follows
// OpenCV 4.6's FFmpeg backend step by step where that decides the pixels,
// the frame count or the timestamps; the comments say which rule each step
// reproduces.
#include "padface/capture/video_codec.h"

#include <algorithm>
#include <cmath>
#include <climits>
#include <cstdint>
#include <mutex>
#include <thread>

#include <opencv2/core.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/display.h>
#include <libavutil/error.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace padface::capture {
namespace {

void QuietFfmpegOnce() {
  // OpenCV sets FFmpeg's log level to errors only; keep stderr as it was.
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_ERROR); });
}

std::string AvError(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(err, buf, sizeof buf);
  return buf;
}

double R2d(AVRational r) { return r.num == 0 || r.den == 0 ? 0.0 : double(r.num) / double(r.den); }

constexpr double kEpsZero = 0.000025;  // OpenCV's eps_zero

}  // namespace

// ---------------------------------------------------------------------------
struct VideoReader::Impl {
  AVFormatContext* ic = nullptr;
  AVCodecContext* context = nullptr;
  AVStream* stream = nullptr;
  int stream_index = -1;
  AVFrame* picture = nullptr;
  AVFrame* rgb = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int64_t picture_pts = AV_NOPTS_VALUE;
  int64_t frame_number = 0;
  int frame_width = 0, frame_height = 0;  // OpenCV's frame.width/height
  bool have_conversion = false;
  int rotation_deg = 0;

  ~Impl() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&rgb);
    av_frame_free(&picture);
    avcodec_free_context(&context);
    if (ic) avformat_close_input(&ic);
  }

  double Fps() const {
    double fps = R2d(stream->avg_frame_rate);
    if (fps < kEpsZero) fps = R2d(av_guess_frame_rate(ic, stream, nullptr));
    if (fps < kEpsZero) fps = 1.0 / R2d(stream->time_base);
    return fps;
  }
  double DurationSec() const {
    double sec = double(ic->duration) / double(AV_TIME_BASE);
    if (sec < kEpsZero) sec = double(stream->duration) * R2d(stream->time_base);
    return sec;
  }
  int64_t TotalFrames() const {
    int64_t n = stream->nb_frames;
    if (n == 0) {
      // A duration or rate a damaged file makes absurd (inf, NaN, past
      // int64) is no count: 0, unknown (OpenCV's cast would be undefined).
      const double d = std::floor(DurationSec() * Fps() + 0.5);
      n = std::isfinite(d) && d >= 0.0 && d < 9.0e18 ? static_cast<int64_t>(d) : 0;
    }
    return n;
  }

  // One decoded frame into `picture` (OpenCV's grabFrame).
  bool Grab() {
    constexpr int kMaxReadAttempts = 4096, kMaxDecodeAttempts = 64;
    int read_attempts = 0, decode_attempts = 0;
    if (stream->nb_frames > 0 && frame_number > stream->nb_frames) return false;
    picture_pts = AV_NOPTS_VALUE;
    // A frame left in the decoder by the previous packet comes first.
    bool valid = avcodec_receive_frame(context, picture) >= 0;
    while (!valid) {
      av_packet_unref(packet);
      int ret = av_read_frame(ic, packet);
      if (ret == AVERROR(EAGAIN)) continue;
      if (ret == AVERROR_EOF) {  // drain the decoder's delayed frames
        packet->data = nullptr;
        packet->size = 0;
        packet->stream_index = stream_index;
      }
      if (packet->stream_index != stream_index) {
        av_packet_unref(packet);
        if (++read_attempts > kMaxReadAttempts) break;
        continue;
      }
      if (avcodec_send_packet(context, packet) < 0) break;
      ret = avcodec_receive_frame(context, picture);
      if (ret >= 0) {
        // Only a frame that came from a packet read here gets a time; one
        // left over from the previous packet (the drained frames at the end)
        // has none, and OpenCV reports 0 ms for it.
        picture_pts = picture->pts != AV_NOPTS_VALUE && picture->pts != 0 ? picture->pts
                                                                           : picture->pkt_dts;
        valid = true;
      } else if (ret == AVERROR(EAGAIN)) {
        continue;
      } else if (++decode_attempts > kMaxDecodeAttempts) {
        break;
      }
    }
    if (valid) ++frame_number;
    return valid;
  }

  // `picture` as BGR (OpenCV's retrieveFrame and its metadata rotation).
  bool Retrieve(cv::Mat* out) {
    if (!picture->data[0]) return false;
    if (!have_conversion || frame_width != context->width || frame_height != context->height) {
      // The whole coded area is converted, as OpenCV does, then cropped.
      const int bw = context->coded_width, bh = context->coded_height;
      sws = sws_getCachedContext(sws, bw, bh, static_cast<AVPixelFormat>(picture->format), bw, bh,
                                 AV_PIX_FMT_BGR24, SWS_BICUBIC, nullptr, nullptr, nullptr);
      if (!sws) return false;
      av_frame_unref(rgb);
      rgb->format = AV_PIX_FMT_BGR24;
      rgb->width = bw;
      rgb->height = bh;
      if (av_frame_get_buffer(rgb, 32) != 0) return false;
      frame_width = context->width;
      frame_height = context->height;
      have_conversion = true;
    }
    const int bw = context->coded_width, bh = context->coded_height;
    if (out->empty() && rotation_deg == 0 && bw == frame_width && bh >= frame_height &&
        bw == rgb->width && bh == rgb->height &&
        frame_width % 16 == 0) {
      // The frame is the converted picture's top rows: swscale writes the
      // picture straight into the frame's own buffer (one row more than the
      // picture, as av_frame_get_buffer pads `rgb`) instead of into `rgb`,
      // from which the rows were then copied. The same bytes from the same
      // code of swscale: rows as long as `rgb`'s, both buffers 32-byte
      // aligned, whole 16-pixel groups.
      cv::Mat whole(bh + 1, bw, CV_8UC3);
      uint8_t* dst[4] = {whole.data, nullptr, nullptr, nullptr};
      const int dst_linesize[4] = {static_cast<int>(whole.step[0]), 0, 0, 0};
      if (dst_linesize[0] == rgb->linesize[0] && reinterpret_cast<uintptr_t>(whole.data) % 32 == 0) {
        sws_scale(sws, picture->data, picture->linesize, 0, picture->height, dst, dst_linesize);
        *out = whole.rowRange(0, frame_height);
        return true;
      }
    }
    sws_scale(sws, picture->data, picture->linesize, 0, picture->height, rgb->data, rgb->linesize);
    const cv::Mat view(frame_height, frame_width, CV_8UC3, rgb->data[0],
                       static_cast<size_t>(rgb->linesize[0]));
    switch (rotation_deg) {
      case 90:
        cv::rotate(view, *out, cv::ROTATE_90_CLOCKWISE);
        break;
      case 270:
        cv::rotate(view, *out, cv::ROTATE_90_COUNTERCLOCKWISE);
        break;
      case 180:
        cv::rotate(view, *out, cv::ROTATE_180);
        break;
      default:
        view.copyTo(*out);
    }
    return true;
  }
};

VideoReader::VideoReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VideoReader::~VideoReader() = default;

Expected<std::unique_ptr<VideoReader>> VideoReader::Open(const std::string& path) {
  QuietFfmpegOnce();
  auto m = std::make_unique<Impl>();
  int err = avformat_open_input(&m->ic, path.c_str(), nullptr, nullptr);
  if (err < 0)
    return Error{path + ": not a video or image that FFmpeg can decode (" + AvError(err) + ")"};
  err = avformat_find_stream_info(m->ic, nullptr);
  if (err < 0) return Error{path + ": cannot read the streams of the video: " + AvError(err)};
  for (unsigned i = 0; i < m->ic->nb_streams; ++i) {
    AVStream* st = m->ic->streams[i];
    if (st->codecpar->codec_type != AVMEDIA_TYPE_VIDEO) continue;
    const AVCodec* codec = avcodec_find_decoder(st->codecpar->codec_id);
    if (!codec) continue;  // OpenCV too moves on to the next video stream
    m->context = avcodec_alloc_context3(codec);
    if (!m->context) return Error{path + ": out of memory opening the decoder"};
    m->context->thread_count = static_cast<int>(std::min(16u, std::max(1u, std::thread::hardware_concurrency())));
    avcodec_parameters_to_context(m->context, st->codecpar);
    err = avcodec_open2(m->context, codec, nullptr);
    if (err < 0)
      return Error{path + ": cannot open the " + codec->name + " decoder: " + AvError(err)};
    // The container's size wins over what the decoder set (e.g. VP6 in FLV).
    if (st->codecpar->width && m->context->width != st->codecpar->width)
      m->context->width = st->codecpar->width;
    if (st->codecpar->height && m->context->height != st->codecpar->height)
      m->context->height = st->codecpar->height;
    m->stream_index = static_cast<int>(i);
    m->stream = st;
    m->frame_width = m->context->width;
    m->frame_height = m->context->height;
    if (const uint8_t* matrix = av_stream_get_side_data(st, AV_PKT_DATA_DISPLAYMATRIX, nullptr)) {
      // A degenerate matrix gives NaN (OpenCV rounds and negates it: undefined);
      // it, or an angle outside a turn, is no rotation.
      const double r = av_display_rotation_get(reinterpret_cast<const int32_t*>(matrix));
      if (std::isfinite(r) && std::abs(r) <= 360.0) {
        int angle = -cvRound(r);
        if (angle < 0) angle += 360;
        m->rotation_deg = angle;
      }
    }
    break;
  }
  if (!m->stream)
    return Error{path + ": not a video (no video stream that FFmpeg can decode)"};
  m->picture = av_frame_alloc();
  m->rgb = av_frame_alloc();
  m->packet = av_packet_alloc();
  if (!m->picture || !m->rgb || !m->packet) return Error{path + ": out of memory"};
  return std::unique_ptr<VideoReader>(new VideoReader(std::move(m)));
}

bool VideoReader::Read(cv::Mat* bgr) {
  if (!impl_->Grab() || !impl_->Retrieve(bgr)) {
    bgr->release();
    return false;
  }
  return true;
}

double VideoReader::PositionMs() const {
  const Impl& m = *impl_;
  if (m.picture_pts == AV_NOPTS_VALUE) return 0.0;
  // A stream without a start time counts from 0 (OpenCV subtracts
  // AV_NOPTS_VALUE, an int64 overflow); a difference past int64 is taken in
  // double (the same value wherever the int64 one is defined and exact).
  const int64_t start = m.stream->start_time == AV_NOPTS_VALUE ? 0 : m.stream->start_time;
  int64_t diff = 0;
  const double ticks = __builtin_sub_overflow(m.picture_pts, start, &diff)
                           ? double(m.picture_pts) - double(start)
                           : double(diff);
  return ticks * R2d(m.stream->time_base) * 1000.0;
}
double VideoReader::Fps() const { return impl_->Fps(); }
double VideoReader::FrameCount() const { return double(impl_->TotalFrames()); }
int VideoReader::Width() const {
  return impl_->rotation_deg % 180 != 0 ? impl_->frame_height : impl_->frame_width;
}
int VideoReader::Height() const {
  return impl_->rotation_deg % 180 != 0 ? impl_->frame_width : impl_->frame_height;
}

// ---------------------------------------------------------------------------
// The writer follows OpenCV 4.6's CvVideoWriter_FFMPEG: the codec from the
// fourcc (FFV1, mp4v, MJPG), its pixel format (FFV1: BGRA, MJPEG: yuvj420p,
// else yuv420p), bit rate 1.5 x fps x width x height (x3 for MJPEG), qmin 3,
// a key frame every 12, time base 1/fps, BGR24 converted with SWS_BICUBIC,
// frame i at pts i, packets written as they come, the encoder drained at the
// end. Unlike OpenCV it checks every call and the file's I/O state.
struct VideoWriter::Impl {
  std::string path;
  AVFormatContext* oc = nullptr;
  AVCodecContext* context = nullptr;
  AVStream* stream = nullptr;
  AVFrame* picture = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int width = 0, height = 0;
  int64_t frame_index = 0;
  bool header_written = false;
  bool closed = false;
  Status close_status = Status::Ok();

  ~Impl() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&picture);
    avcodec_free_context(&context);
    if (oc) {
      if (oc->pb) avio_closep(&oc->pb);
      avformat_free_context(oc);
    }
  }

  Error Fail(const std::string& what, int err) const {
    return Error{path + ": " + what + ": " + AvError(err)};
  }
  Status IoState(const std::string& what) const {
    if (oc->pb && oc->pb->error < 0) return Fail(what, oc->pb->error);
    return Status::Ok();
  }

  // Sends `frame` (nullptr: drain) and writes every packet the encoder gives.
  Status Encode(AVFrame* frame) {
    int ret = avcodec_send_frame(context, frame);
    if (ret < 0) return Fail("cannot encode frame " + std::to_string(frame_index), ret);
    for (;;) {
      ret = avcodec_receive_packet(context, packet);
      if (ret == AVERROR(EAGAIN) || ret == AVERROR_EOF) break;
      if (ret < 0) return Fail("cannot encode frame " + std::to_string(frame_index), ret);
      packet->stream_index = stream->index;
      av_packet_rescale_ts(packet, context->time_base, stream->time_base);
      ret = av_write_frame(oc, packet);
      av_packet_unref(packet);
      if (ret < 0) return Fail("cannot write (disk full?)", ret);
    }
    return IoState("cannot write (disk full?)");
  }
};

VideoWriter::VideoWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VideoWriter::~VideoWriter() {
  if (impl_) (void)Close();
}

Expected<std::unique_ptr<VideoWriter>> VideoWriter::Open(const std::string& path, VideoCodec codec,
                                                         double fps, int width, int height) {
  QuietFfmpegOnce();
  if (width <= 0 || height <= 0 || !(fps > 0) || !std::isfinite(fps))
    return Error{path + ": a video needs a positive size and frame rate"};
  auto m = std::make_unique<Impl>();
  m->path = path;
  m->width = width;
  m->height = height;
  int err = avformat_alloc_output_context2(&m->oc, nullptr, nullptr, path.c_str());
  if (err < 0 || !m->oc) return Error{path + ": no container format for this file name"};
  AVCodecID id = AV_CODEC_ID_NONE;
  AVPixelFormat pix = AV_PIX_FMT_YUV420P;
  unsigned tag = 0;
  double bitrate_scale = 1.0;
  switch (codec) {
    case VideoCodec::kFfv1:
      id = AV_CODEC_ID_FFV1, pix = AV_PIX_FMT_BGRA, tag = MKTAG('F', 'F', 'V', '1');
      break;
    case VideoCodec::kMpeg4:
      id = AV_CODEC_ID_MPEG4, pix = AV_PIX_FMT_YUV420P, tag = MKTAG('m', 'p', '4', 'v');
      break;
    case VideoCodec::kMjpeg:
      id = AV_CODEC_ID_MJPEG, pix = AV_PIX_FMT_YUVJ420P, tag = MKTAG('M', 'J', 'P', 'G');
      bitrate_scale = 3.0;
      break;
  }
  const AVCodec* encoder = avcodec_find_encoder(id);
  if (!encoder) return Error{path + ": FFmpeg has no " + avcodec_get_name(id) + " encoder"};
  m->stream = avformat_new_stream(m->oc, nullptr);
  m->context = avcodec_alloc_context3(encoder);
  if (!m->stream || !m->context) return Error{path + ": out of memory"};
  AVCodecContext* c = m->context;
  c->codec_id = id;
  c->codec_type = AVMEDIA_TYPE_VIDEO;
  c->codec_tag = tag;
  const double bitrate = std::min(bitrate_scale * fps * width * height, double(INT_MAX / 2));
  c->bit_rate = std::min<int64_t>(int64_t(bitrate) + int64_t(bitrate) / 2, INT_MAX);
  c->qmin = 3;
  c->width = width;
  c->height = height;
  int rate = static_cast<int>(fps + 0.5), rate_base = 1;
  while (std::fabs(double(rate) / rate_base - fps) > 0.001) {
    rate_base *= 10;
    rate = static_cast<int>(fps * rate_base + 0.5);
  }
  c->time_base = AVRational{rate_base, rate};
  c->gop_size = 12;
  c->pix_fmt = pix;
  if (m->oc->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  m->stream->avg_frame_rate = AVRational{rate, rate_base};
  m->stream->time_base = c->time_base;
  err = avcodec_open2(c, encoder, nullptr);
  if (err < 0) return m->Fail(std::string("cannot open the ") + encoder->name + " encoder", err);
  err = avcodec_parameters_from_context(m->stream->codecpar, c);
  if (err < 0) return m->Fail("cannot set up the video stream", err);
  if (!(m->oc->oformat->flags & AVFMT_NOFILE)) {
    err = avio_open(&m->oc->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (err < 0) return m->Fail("cannot write", err);
  }
  err = avformat_write_header(m->oc, nullptr);
  if (err < 0) return m->Fail("cannot write the video header", err);
  m->header_written = true;
  if (Status st = m->IoState("cannot write the video header"); !st) return st.error();
  m->sws = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, pix, SWS_BICUBIC,
                          nullptr, nullptr, nullptr);
  m->picture = av_frame_alloc();
  m->packet = av_packet_alloc();
  if (!m->sws || !m->picture || !m->packet) return Error{path + ": out of memory"};
  m->picture->format = pix;
  m->picture->width = width;
  m->picture->height = height;
  err = av_frame_get_buffer(m->picture, 32);
  if (err < 0) return m->Fail("out of memory", err);
  return std::unique_ptr<VideoWriter>(new VideoWriter(std::move(m)));
}

Status VideoWriter::Write(const cv::Mat& bgr) {
  Impl& m = *impl_;
  if (m.closed) return Error{m.path + ": the video is already closed"};
  if (bgr.type() != CV_8UC3 || bgr.cols != m.width || bgr.rows != m.height)
    return Error{m.path + ": a frame must be 8-bit BGR " + std::to_string(m.width) + "x" +
                 std::to_string(m.height)};
  int err = av_frame_make_writable(m.picture);
  if (err < 0) return m.Fail("out of memory", err);
  const uint8_t* src[1] = {bgr.data};
  const int stride[1] = {static_cast<int>(bgr.step[0])};
  sws_scale(m.sws, src, stride, 0, m.height, m.picture->data, m.picture->linesize);
  m.picture->pts = m.frame_index;
  Status st = m.Encode(m.picture);
  ++m.frame_index;
  return st;
}

Status VideoWriter::Close() {
  Impl& m = *impl_;
  if (m.closed) return m.close_status;
  m.closed = true;
  Status st = m.Encode(nullptr);
  if (m.header_written) {
    const int err = av_write_trailer(m.oc);
    if (st && err < 0) st = m.Fail("cannot finish the video (disk full?)", err);
    if (st) st = m.IoState("cannot finish the video (disk full?)");
  }
  if (m.oc->pb) {
    avio_flush(m.oc->pb);
    if (st) st = m.IoState("cannot finish the video (disk full?)");
    const int err = avio_closep(&m.oc->pb);
    if (st && err < 0) st = m.Fail("cannot close the video (disk full?)", err);
  }
  m.close_status = st;
  return st;
}

}  // namespace padface::capture
