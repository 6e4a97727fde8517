#include "swarmcap/track/live.h"

#include <chrono>
#include <climits>
#include <cmath>
#include <deque>
#include <memory>
#include <utility>

#include <fmt/core.h>
#include <fmt/format.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool LiveOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(fps > 0.0 && fps <= 10000.0)) return fail("--fps must be in (0, 10000]");
  if (tracker.init != "auto") return fail("live tracking initialises from the detections (init auto)");
  if (smoother.mode == SmoothMode::kOffline) {
    return fail("--smooth offline needs the whole take; live takes off or lag:N");
  }
  return tracker.IsValid(error) && smoother.IsValid(error);
}

LiveSummary RunLive(const BodyModel& model, const Rig& rig, const LiveOptions& options,
                    LiveDetectionsReader* input, const std::function<bool(const LiveResult&)>& emit) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  const int views = rig.num_cameras();
  Take take;
  take.rig = rig;
  take.info.fps = options.fps;
  take.info.num_frames = INT_MAX;  // unknown: has_frame ends it
  for (int v = 0; v < views; ++v) take.info.views.push_back(rig.cameras[v].name);

  LiveSummary summary;
  long long first = -1;  // the sender's number of tracker frame 0
  LiveFrame next;
  bool have_next = false;
  // The frames read and not yet given out (their closing times and, with
  // lag:N, their estimates).
  struct Pending {
    long long frame = 0;
    std::chrono::steady_clock::time_point closed;
    FrameEstimate estimate;
  };
  std::deque<Pending> pending;
  Detections window;
  int window_frame = -1;
  std::unique_ptr<FixedLagSmoother> lag;
  if (options.smoother.mode == SmoothMode::kFixedLag) {
    lag = std::make_unique<FixedLagSmoother>(model, rig, options.fps, options.smoother);
  }
  BodyData data(model);

  auto give = [&](LiveResult&& r, std::chrono::steady_clock::time_point closed) {
    r.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - closed).count();
    const std::string& s = r.estimate.status;
    if (s == "lost") ++summary.lost;
    if (s == "uncertain") ++summary.uncertain;
    if (s == "recovered") ++summary.recovered;
    ++summary.frames;
    summary.latency_ms.push_back(r.latency_ms);
    summary.solve_ms.push_back(r.solve_ms);
    if (!emit(r)) summary.stopped = true;
  };
  auto give_smoothed = [&](const std::vector<SmoothedFrame>& done, double smoother_ms) {
    for (const SmoothedFrame& s : done) {
      SWARMCAP_CHECK(!pending.empty() && pending.front().frame == first + s.frame);
      Pending p = std::move(pending.front());
      pending.pop_front();
      LiveResult r;
      r.frame = p.frame;
      r.q = s.q;
      ForwardKinematics(model, r.q, &data);
      r.markers = data.markers;
      r.smoothed = true;
      r.solve_ms = p.estimate.ms + smoother_ms / static_cast<double>(done.size());
      r.estimate = std::move(p.estimate);
      give(std::move(r), p.closed);
    }
  };

  TrackStream stream;
  stream.has_frame = [&](int f) {
    if (summary.stopped) return false;
    if (!input->Next(&next)) return false;
    if (f == 0) first = next.frame;
    SWARMCAP_CHECK(next.frame == first + f);
    have_next = true;
    pending.push_back(Pending{next.frame, next.closed, {}});
    return true;
  };
  stream.frame = [&](int f) -> const Detections& {
    if (f == window_frame) return window;
    SWARMCAP_CHECK(have_next && next.frame == first + f);
    window = Detections(INT_MAX, views, f, 1);
    for (int v = 0; v < views; ++v) {
      const std::vector<Eigen::Vector2d>& pts = next.views[v];
      Eigen::Matrix2Xd& m = window.Mutable(f, v);
      m.resize(2, static_cast<Eigen::Index>(pts.size()));
      for (size_t k = 0; k < pts.size(); ++k) m.col(static_cast<Eigen::Index>(k)) = pts[k];
    }
    window_frame = f;
    return window;
  };
  stream.sink = [&](FrameEstimate&& est, const Eigen::Matrix3Xd& markers) {
    const int f = est.frame;
    SWARMCAP_CHECK(!pending.empty() && pending.back().frame == first + f);
    if (lag) {
      const auto t0 = std::chrono::steady_clock::now();
      pending.back().estimate = est;
      const std::vector<SmoothedFrame> done = lag->Push(window, f, est.q);
      give_smoothed(done, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      return;
    }
    Pending p = std::move(pending.back());
    pending.pop_back();
    LiveResult r;
    r.frame = p.frame;
    r.q = est.q;
    r.markers = markers;
    r.solve_ms = est.ms;
    r.estimate = std::move(est);
    give(std::move(r), p.closed);
  };
  TrackTake(take, model, options.tracker, {}, &stream);
  if (lag && !summary.stopped) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<SmoothedFrame> done = lag->Finish();
    give_smoothed(done, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return summary;
}

namespace {

void AppendNumber(std::string* out, double x, int decimals) {
  if (!std::isfinite(x)) {
    out->append("null");
    return;
  }
  fmt::format_to(std::back_inserter(*out), "{:.{}f}", x, decimals);
}

}  // namespace

std::string LiveResultJson(const LiveResult& r) {
  std::string out;
  out.reserve(2048);
  const FrameQuality& q = r.estimate.quality;
  fmt::format_to(std::back_inserter(out), "{{\"frame\":{},\"status\":\"{}\",\"support\":", r.frame, r.estimate.status);
  AppendNumber(&out, q.support, 4);
  out.append(",\"reproj_px\":");
  AppendNumber(&out, q.reproj_px, 3);
  fmt::format_to(std::back_inserter(out), ",\"smoothed\":{},\"solve_ms\":", r.smoothed ? "true" : "false");
  AppendNumber(&out, r.solve_ms, 3);
  out.append(",\"latency_ms\":");
  AppendNumber(&out, r.latency_ms, 3);
  out.append(",\"q\":[");
  for (Eigen::Index i = 0; i < r.q.size(); ++i) {
    if (i) out.push_back(',');
    AppendNumber(&out, r.q[i], 9);
  }
  out.append("],\"markers\":[");
  for (Eigen::Index m = 0; m < r.markers.cols(); ++m) {
    out.append(m ? ",[" : "[");
    for (int k = 0; k < 3; ++k) {
      if (k) out.push_back(',');
      AppendNumber(&out, r.markers(k, m), 6);
    }
    out.push_back(']');
  }
  out.append("]}");
  return out;
}

}  // namespace swarmcap
