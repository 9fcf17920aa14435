#include "viewer/video/video_writer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>

#include "sim/error.h"

namespace unscene {
namespace {

std::string av_message(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return text;
}

struct FormatOutput {
  AVFormatContext* context = nullptr;
  ~FormatOutput() {
    if (!context) return;
    if (context->pb) avio_closep(&context->pb);
    avformat_free_context(context);
  }
};
struct FormatInput {
  AVFormatContext* context = nullptr;
  ~FormatInput() {
    if (context) avformat_close_input(&context);
  }
};
struct CodecContext {
  AVCodecContext* context = nullptr;
  ~CodecContext() {
    if (context) avcodec_free_context(&context);
  }
};
struct FramePtr {
  AVFrame* frame = av_frame_alloc();
  ~FramePtr() { av_frame_free(&frame); }
};
struct PacketPtr {
  AVPacket* packet = av_packet_alloc();
  ~PacketPtr() { av_packet_free(&packet); }
};
struct Scaler {
  SwsContext* context = nullptr;
  ~Scaler() {
    if (context) sws_freeContext(context);
  }
};

}  // namespace

struct VideoWriter::Queue {
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<Image> frames;
  std::vector<Image> spares;  // encoded frames, their buffers kept for reuse
  bool closing = false;
  std::exception_ptr failure;
  std::thread worker;
  static constexpr size_t kDepth = 4;
};

struct VideoWriter::State {
  FormatOutput format;
  CodecContext codec;
  FramePtr frame;
  PacketPtr packet;
  Scaler scaler;
  AVStream* stream = nullptr;
  int width = 0, height = 0;
  int64_t next_pts = 0;
  int64_t packets = 0;  // written to the muxer
};

const std::vector<std::string>& x264_presets() {
  static const std::vector<std::string> presets = {"ultrafast", "superfast", "veryfast", "faster",
                                                   "fast",      "medium",    "slow",     "slower",
                                                   "veryslow",  "placebo"};
  return presets;
}

void check_video_settings(const VideoSettings& s) {
  if (s.fps < 1 || s.fps > 120)
    throw UsageError("--fps must lie in [1, 120], not " + std::to_string(s.fps));
  if (s.crf < 0 || s.crf > 51)
    throw UsageError("--crf must lie in [0, 51], not " + std::to_string(s.crf));
  const auto& presets = x264_presets();
  if (std::find(presets.begin(), presets.end(), s.preset) == presets.end()) {
    std::string known;
    for (const std::string& p : presets) known += (known.empty() ? "" : ", ") + p;
    throw UsageError("--preset must be one of " + known + ", not '" + s.preset + "'");
  }
}

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height,
                         const VideoSettings& s)
    : state_(new State),
      path_(path),
      temporary_(path.string() + ".tmp." + std::to_string(::getpid()) + ".mp4") {
  const std::string where = path.string() + ": ";
  check_video_settings(s);
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error(where + "video dimensions must be even, not " + std::to_string(width) + "x" +
                std::to_string(height));
  State& st = *state_;
  st.width = width, st.height = height;
  av_log_set_level(AV_LOG_ERROR);  // libx264's statistics are not for our users' terminals
  int rc = avformat_alloc_output_context2(&st.format.context, nullptr, "mp4", temporary_.c_str());
  if (rc < 0 || !st.format.context)
    throw Error(where + "cannot create an MP4 container: " + av_message(rc));
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) throw Error(where + "libav has no libx264 encoder");
  st.stream = avformat_new_stream(st.format.context, nullptr);
  st.codec.context = avcodec_alloc_context3(codec);
  if (!st.stream || !st.codec.context) throw Error(where + "cannot allocate the encoder");
  AVCodecContext* c = st.codec.context;
  c->width = width;
  c->height = height;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->time_base = AVRational{1, s.fps};
  c->framerate = AVRational{s.fps, 1};
  c->gop_size = s.fps;  // a keyframe, hence a fragment, every second
  c->max_b_frames = 0;
  c->thread_count = s.threads;
  if (st.format.context->oformat->flags & AVFMT_GLOBALHEADER)
    c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(c->priv_data, "preset", s.preset.c_str(), 0);
  av_opt_set(c->priv_data, "crf", std::to_string(s.crf).c_str(), 0);
  if ((rc = avcodec_open2(c, codec, nullptr)) < 0)
    throw Error(where + "cannot open libx264: " + av_message(rc));
  if ((rc = avcodec_parameters_from_context(st.stream->codecpar, c)) < 0)
    throw Error(where + "cannot set stream parameters: " + av_message(rc));
  st.stream->time_base = c->time_base;
  if ((rc = avio_open(&st.format.context->pb, temporary_.c_str(), AVIO_FLAG_WRITE)) < 0)
    throw Error(where + "cannot write: " + av_message(rc));
  // Every fragment reaches the file as soon as it is muxed (not when libav's buffer fills),
  // and the header at once: a killed run leaves a file that plays to its last fragment.
  st.format.context->flags |= AVFMT_FLAG_FLUSH_PACKETS;
  AVDictionary* options = nullptr;
  av_dict_set(&options, "movflags", "frag_keyframe+empty_moov+default_base_moof", 0);
  av_dict_set(&options, "flush_packets", "1", 0);
  rc = avformat_write_header(st.format.context, &options);
  av_dict_free(&options);
  if (rc < 0) {
    std::filesystem::remove(temporary_);
    throw Error(where + "cannot write the MP4 header: " + av_message(rc));
  }
  avio_flush(st.format.context->pb);
  st.frame.frame->format = AV_PIX_FMT_YUV420P;
  st.frame.frame->width = width;
  st.frame.frame->height = height;
  if ((rc = av_frame_get_buffer(st.frame.frame, 0)) < 0)
    throw Error(where + "cannot allocate a frame: " + av_message(rc));
  st.scaler.context = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height,
                                     AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!st.scaler.context) throw Error(where + "cannot create the colour converter");
  if (s.background) {
    queue_ = std::make_unique<Queue>();
    queue_->worker = std::thread([this] {
      Queue& q = *queue_;
      while (true) {
        Image frame;
        {
          std::unique_lock<std::mutex> lock(q.mutex);
          q.changed.wait(lock, [&] { return !q.frames.empty() || q.closing; });
          if (q.frames.empty()) return;
          frame = std::move(q.frames.front());
          q.frames.pop_front();
        }
        q.changed.notify_all();
        try {
          encode(frame);
          std::lock_guard<std::mutex> lock(q.mutex);
          if (q.spares.size() < Queue::kDepth) q.spares.push_back(std::move(frame));
        } catch (...) {
          std::lock_guard<std::mutex> lock(q.mutex);
          q.failure = std::current_exception();
          q.frames.clear();
          q.closing = true;
          q.changed.notify_all();
          return;
        }
      }
    });
  }
}

VideoWriter::~VideoWriter() {
  if (queue_ && queue_->worker.joinable()) {
    {
      std::lock_guard<std::mutex> lock(queue_->mutex);
      queue_->closing = true;
      if (!closed_) queue_->frames.clear();
    }
    queue_->changed.notify_all();
    queue_->worker.join();
  }
  if (!closed_) {
    // Abandoned (an exception on the way): no partial file under any name.
    state_.reset();
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
}

void VideoWriter::write(const Image& image) { write(Image(image)); }

void VideoWriter::write(Image&& image) {
  if (image.width != state_->width || image.height != state_->height)
    throw Error(path_.string() + ": frame size " + std::to_string(image.width) + "x" +
                std::to_string(image.height) + " differs from the video's");
  ++frames_;
  if (!queue_) {
    encode(image);
    if (spares_.empty()) spares_.push_back(std::move(image));
    return;
  }
  Queue& q = *queue_;
  std::unique_lock<std::mutex> lock(q.mutex);
  q.changed.wait(lock, [&] { return q.frames.size() < Queue::kDepth || q.failure; });
  if (q.failure) std::rethrow_exception(q.failure);
  q.frames.push_back(std::move(image));
  q.changed.notify_all();
}

Image VideoWriter::spare() {
  std::vector<Image>* spares = &spares_;
  std::unique_lock<std::mutex> lock;
  if (queue_) spares = &queue_->spares, lock = std::unique_lock<std::mutex>(queue_->mutex);
  if (spares->empty()) return {};
  Image image = std::move(spares->back());
  spares->pop_back();
  return image;
}

void VideoWriter::encode(const Image& image) {
  State& st = *state_;
  const std::string where = path_.string() + ": ";
  int rc = av_frame_make_writable(st.frame.frame);
  if (rc < 0) throw Error(where + "frame not writable: " + av_message(rc));
  const uint8_t* source[1] = {image.rgb.data()};
  const int stride[1] = {3 * image.width};
  sws_scale(st.scaler.context, source, stride, 0, image.height, st.frame.frame->data,
            st.frame.frame->linesize);
  st.frame.frame->pts = st.next_pts++;
  if ((rc = avcodec_send_frame(st.codec.context, st.frame.frame)) < 0)
    throw Error(where + "encoder: " + av_message(rc));
  drain();
}

void VideoWriter::close() {
  if (closed_) return;
  if (queue_) {
    {
      std::lock_guard<std::mutex> lock(queue_->mutex);
      queue_->closing = true;
    }
    queue_->changed.notify_all();
    queue_->worker.join();
    if (queue_->failure) std::rethrow_exception(queue_->failure);
  }
  State& st = *state_;
  const std::string where = path_.string() + ": ";
  int rc = avcodec_send_frame(st.codec.context, nullptr);
  if (rc < 0) throw Error(where + "encoder: " + av_message(rc));
  drain();
  if ((rc = av_write_trailer(st.format.context)) < 0)
    throw Error(where + "cannot finish the file: " + av_message(rc));
  avio_closep(&st.format.context->pb);
  std::error_code ec;
  std::filesystem::rename(temporary_, path_, ec);
  if (ec) throw Error(where + "cannot write: " + ec.message());
  closed_ = true;
}

void VideoWriter::drain() {
  State& st = *state_;
  const std::filesystem::path& path = path_;
  while (true) {
    const int rc = avcodec_receive_packet(st.codec.context, st.packet.packet);
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
    if (rc < 0) throw Error(path.string() + ": encoder: " + av_message(rc));
    st.packet.packet->duration = 1;  // one frame, in the encoder's time base
    av_packet_rescale_ts(st.packet.packet, st.codec.context->time_base, st.stream->time_base);
    st.packet.packet->stream_index = st.stream->index;
    const int w = av_interleaved_write_frame(st.format.context, st.packet.packet);
    if (w < 0) throw Error(path.string() + ": cannot write: " + av_message(w));
    // The first frame is a fragment of its own: the file plays from the first second on,
    // not only once the second keyframe closes the first fragment.
    if (st.packets++ == 0) {
      const int f = av_write_frame(st.format.context, nullptr);
      if (f < 0) throw Error(path.string() + ": cannot write: " + av_message(f));
      avio_flush(st.format.context->pb);
    }
  }
}

VideoInfo probe_video(const std::filesystem::path& path) {
  const std::string where = path.string() + ": ";
  FormatInput input;
  int rc = avformat_open_input(&input.context, path.c_str(), nullptr, nullptr);
  if (rc < 0) throw Error(where + "cannot open: " + av_message(rc));
  if ((rc = avformat_find_stream_info(input.context, nullptr)) < 0)
    throw Error(where + "no stream info: " + av_message(rc));
  const int index = av_find_best_stream(input.context, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (index < 0) throw Error(where + "no video stream");
  const AVCodecParameters* par = input.context->streams[index]->codecpar;
  VideoInfo info;
  info.codec = avcodec_get_name(par->codec_id);
  info.pixel_format =
      par->format >= 0 ? av_get_pix_fmt_name(static_cast<AVPixelFormat>(par->format)) : "unknown";
  info.width = par->width;
  info.height = par->height;
  const AVCodec* decoder = avcodec_find_decoder(par->codec_id);
  if (!decoder) throw Error(where + "no decoder for " + info.codec);
  CodecContext codec;
  codec.context = avcodec_alloc_context3(decoder);
  avcodec_parameters_to_context(codec.context, par);
  if ((rc = avcodec_open2(codec.context, decoder, nullptr)) < 0)
    throw Error(where + "cannot open the decoder: " + av_message(rc));
  PacketPtr packet;
  FramePtr frame;
  auto receive = [&] {
    while (avcodec_receive_frame(codec.context, frame.frame) == 0) ++info.frames;
  };
  while (av_read_frame(input.context, packet.packet) >= 0) {
    if (packet.packet->stream_index == index &&
        avcodec_send_packet(codec.context, packet.packet) >= 0)
      receive();
    av_packet_unref(packet.packet);
  }
  avcodec_send_packet(codec.context, nullptr);
  receive();
  return info;
}

}  // namespace unscene
