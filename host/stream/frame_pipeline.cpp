// The streaming pipeline: decode workers -> GPU thread -> encode workers (host/stream/frame_pipeline.h).
#include "host/stream/frame_pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <span>
#include <stdexcept>
#include <thread>

#include "engine/gpu/context.h"

namespace vircam {
namespace {

using Clock = std::chrono::steady_clock;

bool IsJpeg(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e == ".jpg" || e == ".jpeg";
}

// JPEG stores 8-bit gray or RGB: what a view must be converted to before it is written as one.
Image ForJpeg(Image im) {
  if (im.type != PixelType::U8) im = ConvertPixelType(im, PixelType::U8);
  if (im.channels == 2) im = ConvertChannels(im, 1);
  if (im.channels == 4) im = ConvertChannels(im, 3);
  return im;
}

size_t Bytes(int w, int h, int channels, PixelType t) {
  return size_t(w) * size_t(h) * size_t(channels) * BytesPerChannel(t);
}

// "<file>: reason" -> "reason" when the failure names the file anyway.
std::string Reason(const std::exception& e, const std::filesystem::path& file) {
  std::string r = e.what();
  const std::string prefix = file.string() + ": ";
  if (r.rfind(prefix, 0) == 0) r = r.substr(prefix.size());
  return r;
}

struct Decoded {
  size_t task;
  // The frame: decoded straight into its device buffer (resident), or into `image` where it is
  // converted before the remap (ForJpeg).
  Image image;
  std::optional<Remapper::ResidentImage> resident;
  size_t input_bytes;             // reserved for the decoded input, given back after the remap
  std::vector<size_t> view_bytes;  // reserved per view result, given back once it is written
};

struct Encoded {
  size_t task, view;
  RemapResult result;
  size_t bytes;
};

class Pipeline {
 public:
  Pipeline(const std::vector<FrameTask>& tasks, const StreamOptions& o, gpu::Context& ctx)
      : tasks_(tasks), o_(o), ctx_(ctx), remapper_(ctx, RemapperOptions{.plan_cache_bytes = o.plan_cache_bytes}), remaining_(tasks.size()) {
    budget_ = o.memory_budget ? o.memory_budget : DefaultMemoryBudget();
    max_in_flight_ = o.max_frames_in_flight ? o.max_frames_in_flight : 4 * std::max<size_t>(1, o.max_frames_per_submit);
    for (size_t i = 0; i < tasks.size(); ++i) {
      remaining_[i] = tasks[i].views.size();
      progress_.views_total += tasks[i].views.size();
    }
    progress_.frames_total = tasks.size();
  }

  StreamStats Run() {
    start_ = Clock::now();
    const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
    const int decoders = o_.decode_threads > 0 ? o_.decode_threads : hw;
    const int encoders = o_.encode_threads > 0 ? o_.encode_threads : hw;
    decoders_alive_ = decoders;
    std::vector<std::thread> threads;
    for (int i = 0; i < decoders; ++i) threads.emplace_back([this] { DecodeLoop(); });
    threads.emplace_back([this] { GpuLoop(); });
    for (int i = 0; i < encoders; ++i) threads.emplace_back([this] { EncodeLoop(); });
    for (std::thread& t : threads) t.join();
    stats_.frames = tasks_.size();
    stats_.seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    stats_.peak_reserved_bytes = peak_;
    stats_.peak_frames_in_flight = peak_in_flight_;
    return stats_;
  }

 private:
  // ---- memory budget
  void Reserve(size_t bytes) {
    std::unique_lock lock(m_);
    // A frame larger than the whole budget runs when nothing else is in flight.
    cv_budget_.wait(lock, [&] { return reserved_ == 0 || reserved_ + bytes <= budget_; });
    reserved_ += bytes;
    peak_ = std::max(peak_, reserved_);
  }
  void Release(size_t bytes) {
    {
      std::lock_guard lock(m_);
      reserved_ -= bytes;
    }
    cv_budget_.notify_all();
  }

  // ---- frames in flight: taken before a frame is decoded, given back when its last view is done
  void EnterFlight() {
    std::unique_lock lock(m_);
    cv_budget_.wait(lock, [&] { return in_flight_ < max_in_flight_; });
    peak_in_flight_ = std::max(peak_in_flight_, ++in_flight_);
  }
  void LeaveFlight() {
    {
      std::lock_guard lock(m_);
      in_flight_--;
    }
    cv_budget_.notify_all();
  }

  // ---- outcomes (callbacks one at a time)
  void ViewsDone(size_t task, size_t n) {
    if (n == 0) return;
    bool frame_done = false;
    {
      std::lock_guard lock(report_m_);
      progress_.views_done += n;
      remaining_[task] -= n;
      if (remaining_[task] == 0) {
        frame_done = true;
        progress_.frames_done++;
        progress_.seconds = std::chrono::duration<double>(Clock::now() - start_).count();
        if (o_.on_progress) o_.on_progress(progress_);
      }
    }
    if (frame_done) LeaveFlight();
  }
  void FailFrame(size_t task, const std::filesystem::path& file, const std::string& reason) {
    const FrameTask& t = tasks_[task];
    {
      std::lock_guard lock(report_m_);
      StreamFailure f{file, reason, {}};
      for (const ViewTask& v : t.views) f.tags.push_back(v.tag);
      stats_.frames_failed++;
      stats_.views_failed += t.views.size();
      if (o_.on_failure) o_.on_failure(f);
    }
    ViewsDone(task, t.views.size());
  }

  // ---- decode workers
  void DecodeLoop() {
    for (size_t i; (i = next_task_.fetch_add(1)) < tasks_.size();) Decode(i);
    {
      std::lock_guard lock(m_);
      decoders_alive_--;
    }
    cv_decoded_.notify_all();
  }

  void Decode(size_t i) {
    const FrameTask& t = tasks_[i];
    if (t.views.empty()) {
      std::lock_guard lock(report_m_);
      progress_.frames_done++;
      return;
    }
    EnterFlight();  // left when the frame's last view is done (ViewsDone), failed or written
    size_t reserved = 0;
    try {
      const ImageInfo info = ProbeImage(t.input);
      remapper_.RequireInputFits(info.width, info.height, info.channels, info.type);
      // When every view is a JPEG, the frame is converted to 8-bit gray/RGB once, before the remap.
      const bool jpeg_only = std::all_of(t.views.begin(), t.views.end(), [](const ViewTask& v) { return IsJpeg(v.image); });
      int channels = info.channels;
      PixelType type = info.type;
      if (jpeg_only) {
        type = PixelType::U8;
        channels = channels == 2 ? 1 : channels == 4 ? 3 : channels;
      }
      // The input is reserved at its size on the device (8-bit RGB is RGBx there), which is also at
      // least what the host decode below holds.
      Decoded d{i, Image(), std::nullopt, Remapper::InputBytes(info.width, info.height, info.channels, info.type), {}};
      for (const ViewTask& v : t.views)
        d.view_bytes.push_back(Bytes(v.output.camera.width(), v.output.camera.height(), channels, type) +
                               (v.mask ? Bytes(v.output.camera.width(), v.output.camera.height(), 1, PixelType::U8) : 0));
      size_t total = d.input_bytes;
      for (size_t b : d.view_bytes) total += b;
      Reserve(total);
      reserved = total;
      if (channels == info.channels && type == info.type) {
        // Decoded into the device's layout in place: no copy (nor RGBx expansion) on upload.
        d.resident = Remapper::UploadWith(ctx_, info.width, info.height, info.channels, info.type,
                                          [&](const Remapper::InputPixels& p) { ReadImageInto(t.input, info, p.data, p.pixel_stride, p.row_stride); });
      } else {
        d.image = ForJpeg(ReadImage(t.input));
      }
      {
        std::lock_guard lock(m_);
        decoded_.push_back(std::move(d));
      }
      cv_decoded_.notify_one();
    } catch (const std::exception& e) {
      if (reserved) Release(reserved);
      FailFrame(i, t.input, Reason(e, t.input));
    }
  }

  // ---- the GPU thread
  void GpuLoop() {
    for (;;) {
      std::vector<Decoded> batch;
      {
        std::unique_lock lock(m_);
        cv_decoded_.wait(lock, [&] { return !decoded_.empty() || decoders_alive_ == 0; });
        if (decoded_.empty()) break;
        while (!decoded_.empty() && batch.size() < std::max<size_t>(1, o_.max_frames_per_submit)) {
          batch.push_back(std::move(decoded_.front()));
          decoded_.pop_front();
        }
      }
      Remap(batch);
    }
    {
      std::lock_guard lock(m_);
      gpu_done_ = true;
    }
    cv_encode_.notify_all();
  }

  std::vector<RemapResult> RunOnDevice(std::span<Decoded> frames) {
    std::vector<Remapper::Input> inputs;
    std::vector<Remapper::Job> jobs;
    // The results' images first, as the jobs' image_into / mask_into: where the device can import
    // their memory the kernel writes them in place, with no copy back (RemapperOptions).
    std::vector<RemapResult> results;
    for (size_t k = 0; k < frames.size(); ++k) {
      const FrameTask& t = tasks_[frames[k].task];
      const Decoded& d = frames[k];
      const int w = d.resident ? d.resident->width() : d.image.width, h = d.resident ? d.resident->height() : d.image.height;
      const int channels = d.resident ? d.resident->channels() : d.image.channels;
      const PixelType type = d.resident ? d.resident->type() : d.image.type;
      inputs.push_back({d.resident ? nullptr : &d.image, t.input_camera ? *t.input_camera : Camera::Equirect(w, h),
                        d.resident ? &*d.resident : nullptr});
      for (const ViewTask& v : t.views) {
        const Camera& oc = v.output.camera;
        RemapResult& r = results.emplace_back();
        r.image = Image(oc.width(), oc.height(), channels, type);
        if (v.mask) r.mask = Image(oc.width(), oc.height(), 1, PixelType::U8);
        Remapper::Job job{k, v.output, v.mask.has_value()};
        job.image_into = r.image.data;
        if (v.mask) job.mask_into = r.mask.data;
        jobs.push_back(job);
      }
    }
    remapper_.Run(inputs, jobs);
    stats_.submissions++;  // only the GPU thread writes it
    return results;
  }

  void Remap(std::vector<Decoded>& batch) {
    std::vector<std::optional<std::vector<RemapResult>>> results(batch.size());
    try {
      std::vector<RemapResult> all = RunOnDevice(batch);
      size_t j = 0;
      for (size_t k = 0; k < batch.size(); ++k) {
        results[k].emplace();
        for (size_t v = 0; v < tasks_[batch[k].task].views.size(); ++v) results[k]->push_back(std::move(all[j++]));
      }
    } catch (const std::exception&) {
      // Find the frame at fault: each one alone.
      for (size_t k = 0; k < batch.size(); ++k) {
        const FrameTask& t = tasks_[batch[k].task];
        try {
          results[k] = RunOnDevice(std::span(&batch[k], 1));
        } catch (const std::exception& e) {
          FailFrame(batch[k].task, t.input, "remap failed: " + Reason(e, t.input));
        }
      }
    }
    for (size_t k = 0; k < batch.size(); ++k) {
      Decoded& d = batch[k];
      d.image = Image();
      d.resident.reset();
      Release(d.input_bytes);
      if (!results[k]) {
        size_t views = 0;
        for (size_t b : d.view_bytes) views += b;
        Release(views);
        continue;
      }
      {
        std::lock_guard lock(m_);
        for (size_t v = 0; v < results[k]->size(); ++v)
          encode_.push_back({d.task, v, std::move((*results[k])[v]), d.view_bytes[v]});
      }
      cv_encode_.notify_all();
    }
  }

  // ---- encode workers
  void EncodeLoop() {
    for (;;) {
      Encoded e;
      {
        std::unique_lock lock(m_);
        cv_encode_.wait(lock, [&] { return !encode_.empty() || gpu_done_; });
        if (encode_.empty()) return;
        e = std::move(encode_.front());
        encode_.pop_front();
      }
      const ViewTask& v = tasks_[e.task].views[e.view];
      std::filesystem::path at = v.image;
      try {
        // The mask first: an existing image (what a resumed run checks) implies its mask.
        if (v.mask) {
          at = *v.mask;
          WriteImage(*v.mask, e.result.mask, o_.write);
        }
        at = v.image;
        WriteImage(v.image, IsJpeg(v.image) ? ForJpeg(std::move(e.result.image)) : e.result.image, o_.write);
        std::lock_guard lock(report_m_);
        stats_.views_written++;
        if (o_.on_written) o_.on_written(v);
      } catch (const std::exception& ex) {
        std::lock_guard lock(report_m_);
        stats_.views_failed++;
        if (o_.on_failure) o_.on_failure(StreamFailure{at, Reason(ex, at), {v.tag}});
      }
      e.result = RemapResult();
      Release(e.bytes);
      ViewsDone(e.task, 1);
    }
  }

  const std::vector<FrameTask>& tasks_;
  const StreamOptions& o_;
  gpu::Context& ctx_;
  Remapper remapper_;
  Clock::time_point start_;

  std::mutex m_;  // guards the queues and the budget
  std::condition_variable cv_budget_, cv_decoded_, cv_encode_;
  size_t budget_ = 0, reserved_ = 0, peak_ = 0;
  size_t max_in_flight_ = 0, in_flight_ = 0, peak_in_flight_ = 0;
  std::atomic<size_t> next_task_{0};
  int decoders_alive_ = 0;
  std::deque<Decoded> decoded_;
  bool gpu_done_ = false;
  std::deque<Encoded> encode_;

  std::mutex report_m_;  // guards the outcomes and serializes the callbacks
  std::vector<size_t> remaining_;
  StreamProgress progress_;
  StreamStats stats_;
};

}  // namespace

void StreamOptions::Check() const {
  write.Check();
  if (decode_threads < 0 || encode_threads < 0) throw std::invalid_argument("thread counts must be >= 0 (0: one per hardware thread)");
  if (max_frames_per_submit == 0) throw std::invalid_argument("max_frames_per_submit must be >= 1");
}

size_t DefaultMemoryBudget() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  const size_t phys = pages > 0 && page > 0 ? size_t(pages) * size_t(page) : (size_t(4) << 30);
  return std::clamp(phys / 4, size_t(256) << 20, size_t(8) << 30);
}

StreamStats RunFramePipeline(const std::vector<FrameTask>& tasks, const StreamOptions& options, gpu::Context& context) {
  options.Check();
  return Pipeline(tasks, options, context).Run();
}

}  // namespace vircam
