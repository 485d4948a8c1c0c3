// The libav video reader (libav_reader.hpp). The only translation unit that
// includes FFmpeg's headers.
//
// Threading. FFmpeg 5.1's MJPEG decoder has neither frame nor slice threads
// (AV_CODEC_CAP_FRAME_THREADS/SLICE_THREADS unset: `ffmpeg -threads 2`
// decodes MJPEG on one core), so for intra-only codecs this reader runs N
// decoder instances itself, packet k on instance k mod N, and hands the
// frames out in packet order. An intra-only packet decodes without the ones
// before it, except for tables a JPEG may inherit from an earlier frame
// (quantisation and Huffman tables persist in a decoder instance): every
// MJPEG packet is checked to carry its own DQT and to carry a DHT exactly
// when the first packet does; a stream that breaks the rule is decoded again
// on one instance from its start, skipping the frames already handed out, so
// the planes never depend on the thread count. Other codecs (H.264, …) use
// libavcodec's own frame/slice threads, which are bit-exact by design.
#include "libav_reader.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/pixdesc.h>
}

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

#include "selfcharge/core/error.hpp"

namespace selfcharge::imaging::detail {

namespace {

struct Decoded {
  cv::Mat gray;
  double pos_ms = 0;
};

double r2d(AVRational r) { return r.num == 0 || r.den == 0 ? 0.0 : static_cast<double>(r.num) / r.den; }

// An 8-bit luma plane in plane 0, one byte per sample: planar or semi-planar
// YUV/YUVJ and gray. Packed (YUYV), RGB, palette and >8-bit formats are not.
bool has_luma_plane(AVPixelFormat f) {
  const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(f);
  if (!d || d->nb_components < 1) return false;
  if (d->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_BITSTREAM |
                  AV_PIX_FMT_FLAG_HWACCEL | AV_PIX_FMT_FLAG_BAYER))
    return false;
  const AVComponentDescriptor& c = d->comp[0];
  return c.plane == 0 && c.depth == 8 && c.step == 1 && c.offset == 0 && c.shift == 0;
}

// Full ("JPEG") range: the YUVJ formats and gray (swscale treats both so),
// or a frame that says so. Everything else is read as limited range, as
// swscale does for YUV without a range.
bool full_range(const AVFrame* f) {
  switch (static_cast<AVPixelFormat>(f->format)) {
    case AV_PIX_FMT_YUVJ420P:
    case AV_PIX_FMT_YUVJ422P:
    case AV_PIX_FMT_YUVJ444P:
    case AV_PIX_FMT_YUVJ440P:
    case AV_PIX_FMT_YUVJ411P:
    case AV_PIX_FMT_GRAY8:
      return true;
    default:
      return f->color_range == AVCOL_RANGE_JPEG;
  }
}

// (Y - 16) * 255 / 219 rounded, clipped: limited-range luma to 0..255.
const cv::Mat& limited_to_full_lut() {
  static const cv::Mat lut = [] {
    cv::Mat m(1, 256, CV_8U);
    for (int y = 0; y < 256; ++y) {
      const double v = std::round((y - 16) * 255.0 / 219.0);
      m.at<std::uint8_t>(y) = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
    }
    return m;
  }();
  return lut;
}

// Recycled gray planes of one decoder instance. A plane is free again when
// nothing but the pool refers to it (cv::Mat's atomic reference count): a
// fresh 300 KB buffer per frame is memory the allocator maps and trims again,
// and its page faults and copy were ~13 % of superpose's CPU (perf, 0.18 s
// per 10 s of 640x480). The decoder's own buffers are not handed out
// instead: MJPEG leaves a damaged frame's undecoded blocks as the buffer
// held, and which buffer it gets would then depend on how many frames the
// consumer still holds, i.e. on timing.
class PlanePool {
 public:
  cv::Mat get(int rows, int cols) {
    for (const auto& m : planes_)
      if (m.rows == rows && m.cols == cols && __atomic_load_n(&m.u->refcount, __ATOMIC_ACQUIRE) == 1)
        return m;
    cv::Mat m(rows, cols, CV_8U);
    if (planes_.size() < kMax) planes_.push_back(m);
    return m;
  }

 private:
  // More frames than this in flight (queues of the reader and the
  // prefetcher) get buffers of their own.
  static constexpr std::size_t kMax = 64;
  std::vector<cv::Mat> planes_;
};

cv::Mat luma(const AVFrame* f, LumaMapping mapping, PlanePool& pool) {
  if (!has_luma_plane(static_cast<AVPixelFormat>(f->format)))
    throw InputError(std::string("a frame changes to pixel format ") +
                     (av_get_pix_fmt_name(static_cast<AVPixelFormat>(f->format))
                          ? av_get_pix_fmt_name(static_cast<AVPixelFormat>(f->format))
                          : "?") +
                     ", which has no 8-bit luma plane; set {SuperpositionOptions.video_reader} to opencv");
  const cv::Mat y(f->height, f->width, CV_8U, f->data[0], static_cast<std::size_t>(f->linesize[0]));
  cv::Mat out = pool.get(f->height, f->width);
  if (mapping == LumaMapping::ExpandLimited && !full_range(f))
    cv::LUT(y, limited_to_full_lut(), out);
  else
    y.copyTo(out);
  return out;
}

// Marker segments of a JPEG before its first SOS: which tables it defines.
struct JpegTables {
  bool ok = false, dqt = false, dht = false;
};
JpegTables scan_jpeg(const std::uint8_t* p, int size) {
  JpegTables t;
  int i = 0;
  while (i + 1 < size && !(p[i] == 0xFF && p[i + 1] == 0xD8)) ++i;  // SOI (AVI may pad)
  i += 2;
  while (i + 3 < size) {
    if (p[i] != 0xFF) return t;
    const std::uint8_t m = p[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0xDA) {  // SOS: the tables are all defined before it
      t.ok = true;
      return t;
    }
    if (m == 0xDB) t.dqt = true;
    if (m == 0xC4) t.dht = true;
    if ((m >= 0xD0 && m <= 0xD7) || m == 0x01) {
      i += 2;
      continue;
    }
    i += 2 + (p[i + 2] << 8 | p[i + 3]);
  }
  return t;
}

AVCodecContext* open_decoder(const AVCodec* codec, const AVStream* st, int threads) {
  AVCodecContext* c = avcodec_alloc_context3(codec);
  if (!c) throw RuntimeError("out of memory opening a video decoder");
  if (avcodec_parameters_to_context(c, st->codecpar) < 0) {
    avcodec_free_context(&c);
    throw InputError("cannot set up the video decoder");
  }
  c->pkt_timebase = st->time_base;
  c->thread_count = threads;
  c->thread_type = FF_THREAD_FRAME | FF_THREAD_SLICE;
  if (avcodec_open2(c, codec, nullptr) < 0) {
    avcodec_free_context(&c);
    throw InputError(std::string("cannot open FFmpeg's ") + codec->name + " decoder");
  }
  return c;
}

struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;

// One packet through one decoder instance: frames out, errors counted.
// `pkt` null: flush. The frame's time is the packet's (intra-only,
// `use_packet_time`) or libavcodec's best-effort timestamp.
struct Stamp {
  int64_t start = 0;
  double tb = 0;
  double ms(int64_t ts) const {
    return ts == AV_NOPTS_VALUE ? std::nan("") : static_cast<double>(ts - start) * tb * 1000.0;
  }
};
int decode(AVCodecContext* c, AVFrame* frame, PlanePool& pool, const AVPacket* pkt, const Stamp& stamp,
           LumaMapping mapping, bool use_packet_time, std::vector<Decoded>* out) {
  int errors = 0;
  if (avcodec_send_packet(c, pkt) < 0) ++errors;
  for (;;) {
    const int r = avcodec_receive_frame(c, frame);
    if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) break;
    if (r < 0) {
      ++errors;
      if (!pkt) break;  // a flush that fails ends the stream
      continue;
    }
    int64_t ts = frame->best_effort_timestamp;
    if (use_packet_time && pkt) ts = pkt->pts != AV_NOPTS_VALUE ? pkt->pts : pkt->dts;
    Decoded d;
    d.pos_ms = stamp.ms(ts);
    try {
      d.gray = luma(frame, mapping, pool);
    } catch (...) {
      av_frame_unref(frame);
      throw;
    }
    av_frame_unref(frame);
    out->push_back(std::move(d));
  }
  return errors;
}

}  // namespace

struct LibavReader::Impl {
  std::string path;
  LibavReaderOptions opt;
  AVFormatContext* fmt = nullptr;
  int stream = -1;
  const AVStream* st = nullptr;
  const AVCodec* codec = nullptr;
  Stamp stamp;
  bool parallel = false, mjpeg = false, eof = false;
  int threads = 1;
  int errors = 0;
  long delivered = 0;  // frames handed out (a serial restart skips them)
  long skip = 0;       // frames still to skip after a restart
  std::deque<Decoded> ready;

  // Serial path: one context, libavcodec's threads.
  AVCodecContext* ctx = nullptr;
  AVFrame* frame = nullptr;
  PlanePool pool;

  // Packet-parallel path.
  struct Job {
    PacketPtr pkt;
    std::vector<Decoded> frames;
    int errors = 0;
    bool done = false;
    std::exception_ptr failure;
  };
  struct Worker {
    AVCodecContext* ctx = nullptr;
    AVFrame* frame = nullptr;
    PlanePool pool;
    std::deque<Job*> queue;
    // Each worker waits on its own condition, the consumer on `done`: one
    // shared condition woke every thread at every packet and every decoded
    // frame (~5 futex calls per frame), all but one of them to sleep again.
    std::unique_ptr<std::condition_variable> wake = std::make_unique<std::condition_variable>();
    std::thread th;
  };
  std::vector<Worker> workers;
  std::deque<std::unique_ptr<Job>> jobs;  // in packet order
  std::mutex m;
  std::condition_variable job_done;  // the job `awaited` is done
  const Job* awaited = nullptr;
  bool stop = false;
  long dispatched = 0;
  JpegTables first_tables;
  bool restart_needed = false;  // a packet that needs the tables of an earlier one

  Impl(const std::string& p, const LibavReaderOptions& o) : path(p), opt(o) {
    av_log_set_level(AV_LOG_QUIET);  // one error line is the contract; FFmpeg's own log would break it
    open_input();
  }
  ~Impl() { close(); }

  [[noreturn]] void cannot_open() const {
    throw InputError("cannot decode " + path +
                     ": not a video file FFmpeg can read (corrupt, or wrong extension?)");
  }

  void open_input() {
    if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) < 0) {
      fmt = nullptr;
      cannot_open();
    }
    if (avformat_find_stream_info(fmt, nullptr) < 0) cannot_open();
    stream = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (stream < 0 || !codec) cannot_open();
    for (unsigned i = 0; i < fmt->nb_streams; ++i)
      if (static_cast<int>(i) != stream) fmt->streams[i]->discard = AVDISCARD_ALL;
    st = fmt->streams[stream];
    stamp.start = st->start_time == AV_NOPTS_VALUE ? 0 : st->start_time;
    stamp.tb = r2d(st->time_base);
    threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const AVCodecDescriptor* desc = avcodec_descriptor_get(codec->id);
    const bool intra = desc && (desc->props & AV_CODEC_PROP_INTRA_ONLY);
    const bool own_threads = codec->capabilities & (AV_CODEC_CAP_FRAME_THREADS | AV_CODEC_CAP_SLICE_THREADS);
    mjpeg = codec->id == AV_CODEC_ID_MJPEG;
    parallel = threads > 1 && intra && !own_threads && !restarted;
    if (parallel) {
      workers.resize(static_cast<std::size_t>(threads));
      for (auto& w : workers) {
        w.ctx = open_decoder(codec, st, 1);
        w.frame = av_frame_alloc();
      }
      for (std::size_t i = 0; i < workers.size(); ++i) workers[i].th = std::thread([this, i] { work(i); });
    } else {
      ctx = open_decoder(codec, st, restarted ? 1 : threads);
      frame = av_frame_alloc();
    }
  }
  bool restarted = false;

  void close() {
    {
      std::lock_guard<std::mutex> l(m);
      stop = true;
    }
    for (auto& w : workers) w.wake->notify_all();
    for (auto& w : workers) {
      if (w.th.joinable()) w.th.join();
      av_frame_free(&w.frame);
      avcodec_free_context(&w.ctx);
    }
    workers.clear();
    jobs.clear();
    stop = false;
    dispatched = 0;
    av_frame_free(&frame);
    avcodec_free_context(&ctx);
    if (fmt) avformat_close_input(&fmt);
    eof = false;
  }

  void work(std::size_t i) {
    Worker& w = workers[i];
    for (;;) {
      Job* job = nullptr;
      {
        std::unique_lock<std::mutex> l(m);
        w.wake->wait(l, [&] { return stop || !w.queue.empty(); });
        if (stop) return;
        job = w.queue.front();
        w.queue.pop_front();
      }
      std::vector<Decoded> frames;
      int errs = 0;
      std::exception_ptr failure;
      try {
        errs = decode(w.ctx, w.frame, w.pool, job->pkt.get(), stamp, opt.luma, true, &frames);
      } catch (...) {
        failure = std::current_exception();
      }
      bool wanted = false;
      {
        std::lock_guard<std::mutex> l(m);
        job->frames = std::move(frames);
        job->errors = errs;
        job->failure = failure;
        job->done = true;
        wanted = job == awaited;
      }
      if (wanted) job_done.notify_one();
    }
  }

  // Next video packet, or null at the end (a read error ends the stream:
  // the frame accounting then judges truncation, as with cv::VideoCapture).
  PacketPtr read_packet() {
    PacketPtr p(av_packet_alloc());
    for (;;) {
      const int r = av_read_frame(fmt, p.get());
      if (r == AVERROR(EAGAIN)) continue;
      if (r < 0) return nullptr;
      // Null chunks of a drop-frame AVI ("repeat the previous picture") carry no data.
      if (p->stream_index == stream && p->size > 0) return p;
      av_packet_unref(p.get());
    }
  }

  // Keeps every worker busy: up to 4 packets each in flight.
  void dispatch() {
    while (!eof && !restart_needed && static_cast<long>(jobs.size()) < 4L * threads) {
      PacketPtr p = read_packet();
      if (!p) {
        eof = true;
        break;
      }
      if (mjpeg) {
        const JpegTables t = scan_jpeg(p->data, p->size);
        if (dispatched == 0) first_tables = t;
        if (t.ok && (!t.dqt || t.dht != first_tables.dht)) {
          restart_needed = true;
          break;
        }
      }
      auto job = std::make_unique<Job>();
      job->pkt = std::move(p);
      Worker& w = workers[static_cast<std::size_t>(dispatched % threads)];
      {
        std::lock_guard<std::mutex> l(m);
        w.queue.push_back(job.get());
      }
      jobs.push_back(std::move(job));
      ++dispatched;
      w.wake->notify_one();
    }
  }

  // Decodes until `ready` holds a frame or the stream ends.
  void fill() {
    while (ready.empty()) {
      if (parallel) {
        dispatch();
        if (jobs.empty()) {
          if (restart_needed) {
            restart_serially();
            continue;
          }
          return;
        }
        std::unique_ptr<Job> job = std::move(jobs.front());
        jobs.pop_front();
        {
          std::unique_lock<std::mutex> l(m);
          awaited = job.get();
          job_done.wait(l, [&] { return job->done; });
          awaited = nullptr;
        }
        if (job->failure) std::rethrow_exception(job->failure);
        errors += job->errors;
        for (auto& d : job->frames) ready.push_back(std::move(d));
      } else {
        if (eof) return;
        PacketPtr p = read_packet();
        if (!p) eof = true;
        std::vector<Decoded> frames;
        errors += decode(ctx, frame, pool, p.get(), stamp, opt.luma, false, &frames);
        for (auto& d : frames) ready.push_back(std::move(d));
      }
      while (skip > 0 && !ready.empty()) {
        ready.pop_front();
        --skip;
      }
    }
  }

  // A packet depends on tables of an earlier one: decode the stream again
  // from its start on one decoder instance (the frames already handed out
  // are decoded again and dropped; the file is reopened, never seeked).
  void restart_serially() {
    const long done = delivered;
    close();
    restarted = true;
    restart_needed = false;
    errors = 0;
    ready.clear();
    open_input();
    skip = done;
  }
};

LibavReader::LibavReader(const std::string& path, const LibavReaderOptions& options)
    : impl_(std::make_unique<Impl>(path, options)) {}
LibavReader::~LibavReader() = default;

bool LibavReader::supported() const {
  return has_luma_plane(static_cast<AVPixelFormat>(impl_->st->codecpar->format));
}
std::string LibavReader::pixel_format() const {
  const char* n = av_get_pix_fmt_name(static_cast<AVPixelFormat>(impl_->st->codecpar->format));
  return n ? n : "unknown";
}
std::string LibavReader::codec() const { return impl_->codec->name; }
std::string LibavReader::threading() const {
  if (impl_->parallel) return "packet-parallel " + std::to_string(impl_->threads);
  if (impl_->ctx && impl_->ctx->active_thread_type != 0)
    return "libavcodec threads " + std::to_string(impl_->ctx->thread_count);
  return "single thread";
}

double LibavReader::container_fps() const {
  double fps = r2d(av_guess_frame_rate(impl_->fmt, const_cast<AVStream*>(impl_->st), nullptr));
  if (fps < 1e-9) fps = r2d(impl_->st->avg_frame_rate);
  if (fps < 1e-9) fps = 1.0 / r2d(impl_->st->time_base);
  return fps;
}

double LibavReader::announced_frames() const {
  const AVStream* st = impl_->st;
  if (st->nb_frames > 0) return static_cast<double>(st->nb_frames);
  double sec = static_cast<double>(impl_->fmt->duration) / AV_TIME_BASE;
  if (sec < 1e-9) sec = static_cast<double>(st->duration) * r2d(st->time_base);
  return std::floor(sec * container_fps() + 0.5);
}

bool LibavReader::next(cv::Mat* gray, double* pos_ms) {
  impl_->fill();
  if (impl_->ready.empty()) return false;
  *gray = std::move(impl_->ready.front().gray);
  *pos_ms = impl_->ready.front().pos_ms;
  impl_->ready.pop_front();
  ++impl_->delivered;
  return true;
}

int LibavReader::decode_errors() const { return impl_->errors; }

}  // namespace selfcharge::imaging::detail
