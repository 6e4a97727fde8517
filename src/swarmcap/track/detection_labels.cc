#include "swarmcap/track/detection_labels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>

#include <fmt/core.h>

#include "swarmcap/geometry/triangulation.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool DetectionLabelOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(match_px > 0.0) || !std::isfinite(match_px)) return fail(fmt::format("match_px must be > 0, got {}", match_px));
  if (refine_passes < 0) return fail(fmt::format("refine_passes must be >= 0, got {}", refine_passes));
  if (window_frames < 0) return fail(fmt::format("window_frames must be >= 0, got {}", window_frames));
  if (!(measure_scale >= 1.0) || !std::isfinite(measure_scale)) {
    return fail(fmt::format("measure_scale must be >= 1, got {}", measure_scale));
  }
  if (!(max_offset_m > 0.0) || !std::isfinite(max_offset_m)) {
    return fail(fmt::format("max_offset_m must be > 0, got {}", max_offset_m));
  }
  return true;
}

namespace {

// Projection labelling of one frame (obs holds it) into views_out[v].
void LabelFrame(const FrameObservations& obs, const Eigen::Matrix3Xd& x, double match_px, std::vector<int>* views_out,
                NearestFirstAssignment* assignment) {
  const double gate2 = match_px * match_px;
  for (int v = 0; v < obs.num_views(); ++v) {
    const Eigen::Matrix2Xd& det = obs.undistorted(v);
    assignment->Clear();
    for (int m = 0; m < x.cols(); ++m) {
      Eigen::Vector2d px;
      if (!x.col(m).allFinite() || !obs.Project(v, Eigen::Vector3d(x.col(m)), &px)) continue;
      for (int k = 0; k < det.cols(); ++k) {
        const double d2 = (det.col(k) - px).squaredNorm();
        if (d2 <= gate2) assignment->Add(d2, m, k);
      }
    }
    assignment->Assign(static_cast<int>(x.cols()), &views_out[v]);
  }
}

Matrix34d ProjectionOf(const FrameObservations& obs, int view) {
  const std::array<double, 12>& p = obs.projection(view);
  Matrix34d P;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) P(r, c) = p[r * 4 + c];
  }
  return P;
}

// Where marker m of a frame really is, from its labelled detections
// (labels of the frame's views): nullopt with fewer than 2 views or a view
// that does not reproject within match_px.
std::optional<Eigen::Vector3d> TriangulateLabelled(const FrameObservations& obs, const std::vector<int>* views,
                                                   int marker, double match_px) {
  std::array<Matrix34d, kMaxLikelihoodViews> P;
  std::array<Eigen::Vector2d, kMaxLikelihoodViews> px;
  int n = 0;
  for (int v = 0; v < obs.num_views(); ++v) {
    const std::vector<int>& l = views[v];
    const auto it = std::find(l.begin(), l.end(), marker);
    if (it == l.end()) continue;
    P[n] = ProjectionOf(obs, v);
    px[n] = obs.undistorted(v).col(it - l.begin());
    ++n;
  }
  if (n < 2) return std::nullopt;
  const TriangulationResult t = TriangulateDlt(std::span<const Matrix34d>(P.data(), n),
                                               std::span<const Eigen::Vector2d>(px.data(), n));
  if (!t.ok || !t.in_front_of_all) return std::nullopt;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d h = P[i] * t.point_world.homogeneous();
    if ((h.head<2>() / h.z() - px[i]).norm() > match_px) return std::nullopt;
  }
  return t.point_world;
}

}  // namespace

void NearestFirstAssignment::Assign(int num_markers, std::vector<int>* labels) {
  std::sort(pairs_.begin(), pairs_.end(), [](const Pair& a, const Pair& b) {
    return a.d2 < b.d2 ||
           (a.d2 == b.d2 && (a.marker < b.marker || (a.marker == b.marker && a.observation < b.observation)));
  });
  marker_used_.assign(static_cast<size_t>(num_markers), 0);
  observation_used_.assign(labels->size(), 0);
  std::fill(labels->begin(), labels->end(), -1);
  for (const Pair& p : pairs_) {
    if (marker_used_[p.marker] || observation_used_[p.observation]) continue;
    marker_used_[p.marker] = observation_used_[p.observation] = 1;
    (*labels)[p.observation] = p.marker;
  }
}

std::vector<std::vector<int>> LabelDetections(const Rig& rig, const Detections& detections,
                                              const MarkerTrack& markers, const DetectionLabelOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  const int nv = detections.num_views();
  const int nf = detections.num_frames();
  std::vector<std::vector<int>> labels(static_cast<size_t>(nf) * nv);
  for (int f = 0; f < nf; ++f) {
    for (int v = 0; v < nv; ++v) labels[static_cast<size_t>(f) * nv + v].assign(detections.At(f, v).cols(), -1);
  }
  // The track's entries in frame order (frames in range only).
  std::vector<int> order;
  for (int i = 0; i < markers.size(); ++i) {
    if (markers.frames[i] >= 0 && markers.frames[i] < nf) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return markers.frames[a] < markers.frames[b]; });
  if (order.empty()) return labels;
  const int nm = static_cast<int>(markers.positions[order[0]].cols());

  FrameObservations obs;
  obs.SetRig(rig);
  obs.set_nearest_grid(false);  // (NearestWithin only)
  NearestFirstAssignment assignment;
  auto label_all = [&](const std::vector<Eigen::Matrix3Xd>* moved, double match_px) {
    for (size_t o = 0; o < order.size(); ++o) {
      const int f = markers.frames[order[o]];
      obs.SetFrame(detections, f);
      LabelFrame(obs, moved ? (*moved)[o] : markers.positions[order[o]], match_px,
                 &labels[static_cast<size_t>(f) * nv], &assignment);
    }
  };
  label_all(nullptr, options.refine_passes > 0 ? options.measure_scale * options.match_px : options.match_px);

  // offsets[o * nm + m]: marker m's measured offset in entry o (NaN: none).
  std::vector<Eigen::Vector3d> offsets(order.size() * nm);
  std::vector<Eigen::Matrix3Xd> moved(order.size());
  std::vector<double> values;
  for (int pass = 0; pass < options.refine_passes; ++pass) {
    for (size_t o = 0; o < order.size(); ++o) {
      const int f = markers.frames[order[o]];
      const Eigen::Matrix3Xd& x = markers.positions[order[o]];
      obs.SetFrame(detections, f);
      const std::vector<int>* views = &labels[static_cast<size_t>(f) * nv];
      for (int m = 0; m < nm; ++m) {
        Eigen::Vector3d& d = offsets[o * nm + m];
        d.setConstant(std::numeric_limits<double>::quiet_NaN());
        if (!x.col(m).allFinite()) continue;
        const std::optional<Eigen::Vector3d> real =
            TriangulateLabelled(obs, views, m, (pass == 0 ? options.measure_scale : 1.0) * options.match_px);
        if (real && (*real - x.col(m)).norm() <= options.max_offset_m) d = *real - x.col(m);
      }
    }
    // The running median of each marker's offsets over +-window_frames frames.
    size_t lo = 0, hi = 0;  // entries [lo, hi) in the window of entry o
    for (size_t o = 0; o < order.size(); ++o) {
      const int f = markers.frames[order[o]];
      while (markers.frames[order[lo]] < f - options.window_frames) ++lo;
      while (hi < order.size() && markers.frames[order[hi]] <= f + options.window_frames) ++hi;
      moved[o] = markers.positions[order[o]];
      for (int m = 0; m < nm; ++m) {
        for (int axis = 0; axis < 3; ++axis) {
          values.clear();
          for (size_t j = lo; j < hi; ++j) {
            const double d = offsets[j * nm + m][axis];
            if (!std::isnan(d)) values.push_back(d);
          }
          if (values.empty()) break;
          const size_t mid = values.size() / 2;
          std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
          moved[o](axis, m) += values[mid];
        }
      }
    }
    label_all(&moved, options.match_px);
  }
  return labels;
}

std::vector<std::vector<int>> LabelFramePoints(const std::vector<Eigen::Matrix3Xd>& points,
                                               const MarkerTrack& markers, double match_m) {
  SWARMCAP_CHECK(match_m > 0.0);
  std::vector<std::vector<int>> labels(points.size());
  for (size_t f = 0; f < points.size(); ++f) labels[f].assign(points[f].cols(), -1);
  NearestFirstAssignment assignment;
  const double gate2 = match_m * match_m;
  for (int i = 0; i < markers.size(); ++i) {
    const int f = markers.frames[i];
    if (f < 0 || f >= static_cast<int>(points.size())) continue;
    const Eigen::Matrix3Xd& pts = points[f];
    const Eigen::Matrix3Xd& x = markers.positions[i];
    assignment.Clear();
    for (int m = 0; m < x.cols(); ++m) {
      if (!x.col(m).allFinite()) continue;
      for (Eigen::Index k = 0; k < pts.cols(); ++k) {
        const double d2 = (pts.col(k) - x.col(m)).squaredNorm();
        if (d2 <= gate2) assignment.Add(d2, m, static_cast<int>(k));
      }
    }
    assignment.Assign(static_cast<int>(x.cols()), &labels[f]);
  }
  return labels;
}

}  // namespace swarmcap
