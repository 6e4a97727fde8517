#include "swarmcap/likelihood/frame_points.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rigid.h"
#include "swarmcap/geometry/triangulation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr int kTorsoMarkers[6] = {kLHip, kRHip, kNeck, kPelvis, kLShoulder, kRShoulder};
// Chains hanging from the torso: anchor first.
struct Chain {
  int length;
  int markers[4];
};
constexpr Chain kChains[5] = {{4, {kLShoulder, kLElbow, kLWrist, kLHand}},
                              {4, {kRShoulder, kRElbow, kRWrist, kRHand}},
                              {4, {kLHip, kLKnee, kLAnkle, kLToe}},
                              {4, {kRHip, kRKnee, kRAnkle, kRToe}},
                              {2, {kNeck, kHeadTop}}};

// How far (in tolerances) from its rigid-torso prediction a chain's
// unlabelled anchor may be.
constexpr double kAnchorRadiusTolerances = 5.0;

struct ChainCandidate {
  double score = 0.0;
  // The points of markers[0..]: -1 missing; points[0] is -2 when the torso
  // labelled the anchor.
  int points[4] = {-2, -1, -1, -1};
};

}  // namespace

std::vector<Eigen::Matrix3Xd> LabelPoints(const BodyModel& model, const Eigen::Matrix3Xd& points,
                                          double tolerance_m, int max_candidates) {
  std::vector<Eigen::Matrix3Xd> out;
  const int n = static_cast<int>(points.cols());
  if (n < 3 || max_candidates < 1) return out;
  // The model's layout: the torso markers are rigid with the root; the
  // chains' links have fixed lengths.
  BodyData data(model);
  ForwardKinematics(model, model.RestPose(), &data);
  const Eigen::Matrix3Xd& rest = data.markers;
  auto len = [&](int a, int b) { return (rest.col(a) - rest.col(b)).norm(); };
  auto dist = [&](int i, int j) { return (points.col(i) - points.col(j)).norm(); };
  const double tol = tolerance_m;

  // 1. Torso candidates from triples (l_hip, r_hip, neck).
  struct Torso {
    double score;
    std::array<int, 6> label;          // point of each kTorsoMarkers entry, -1 = missing
    std::array<Eigen::Vector3d, 6> at; // its position (predicted when missing)
  };
  std::vector<Torso> torsos;
  const double l01 = len(kLHip, kRHip), l02 = len(kLHip, kNeck), l12 = len(kRHip, kNeck);
  Eigen::Matrix3Xd tmpl(3, 6);
  for (int k = 0; k < 6; ++k) tmpl.col(k) = rest.col(kTorsoMarkers[k]);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (j == i || std::abs(dist(i, j) - l01) > tol) continue;
      for (int k = 0; k < n; ++k) {
        if (k == i || k == j || std::abs(dist(i, k) - l02) > tol || std::abs(dist(j, k) - l12) > tol) continue;
        Torso t;
        t.label = {i, j, k, -1, -1, -1};
        Eigen::Matrix3d r;
        Eigen::Vector3d tr;
        Eigen::Matrix3Xd dst(3, 3);
        dst << points.col(i), points.col(j), points.col(k);
        RigidAlign(tmpl.leftCols(3), dst, &r, &tr);
        int found = 3;
        for (int m = 3; m < 6; ++m) {
          // The spine bends: the pelvis and shoulders are looked for farther
          // from where the rigid torso puts them.
          const Eigen::Vector3d p = r * tmpl.col(m) + tr;
          int best = -1;
          double bd = 2.5 * tol;
          for (int q = 0; q < n; ++q) {
            if (q == i || q == j || q == k || (m > 3 && (q == t.label[3] || q == t.label[4]))) continue;
            const double d = (points.col(q) - p).norm();
            if (d < bd) {
              bd = d;
              best = q;
            }
          }
          t.label[m] = best;
          found += best >= 0;
        }
        // Refit on everything found.
        Eigen::Matrix3Xd src(3, found), dst2(3, found);
        for (int m = 0, c = 0; m < 6; ++m) {
          if (t.label[m] < 0) continue;
          src.col(c) = tmpl.col(m);
          dst2.col(c++) = points.col(t.label[m]);
        }
        RigidAlign(src, dst2, &r, &tr);
        double sum2 = 0;
        for (int m = 0; m < 6; ++m) {
          t.at[m] = r * tmpl.col(m) + tr;
          if (t.label[m] >= 0) {
            t.at[m] = points.col(t.label[m]);
            sum2 += (points.col(t.label[m]) - (r * tmpl.col(m) + tr)).squaredNorm();
          }
        }
        t.score = std::sqrt(sum2 / found) + tol * (6 - found);
        torsos.push_back(t);
      }
    }
  }
  std::stable_sort(torsos.begin(), torsos.end(), [](const Torso& a, const Torso& b) { return a.score < b.score; });

  // 2. For each of the best torsos, the chains: candidate point sequences
  // whose links match the bone lengths, then the disjoint combination of
  // lowest total error (a missing marker costs `tol`).
  std::vector<std::array<int, 6>> seen;
  for (const Torso& t : torsos) {
    if (static_cast<int>(out.size()) >= max_candidates) break;
    if (std::find(seen.begin(), seen.end(), t.label) != seen.end()) continue;
    seen.push_back(t.label);
    std::vector<bool> used(n, false);
    for (int l : t.label) {
      if (l >= 0) used[l] = true;
    }
    auto anchor_pos = [&](int marker) {
      for (int m = 0; m < 6; ++m) {
        if (kTorsoMarkers[m] == marker) return t.at[m];
      }
      return Eigen::Vector3d(rest.col(marker));
    };
    std::array<std::vector<ChainCandidate>, 5> cands;
    for (int c = 0; c < 5; ++c) {
      const Chain& ch = kChains[c];
      std::vector<ChainCandidate>& list = cands[c];
      // Depth-first over the links.
      ChainCandidate cur;
      std::function<void(int, const Eigen::Vector3d&, double, double)> extend =
          [&](int step, const Eigen::Vector3d& from, double carried_len, double score) {
            if (step == ch.length) {
              cur.score = score;
              list.push_back(cur);
              return;
            }
            const double l = carried_len + len(ch.markers[step - 1], ch.markers[step]);
            bool any = false;
            for (int q = 0; q < n; ++q) {
              if (used[q]) continue;
              const double e = std::abs((points.col(q) - from).norm() - l);
              // A link across a missing marker only bounds the distance.
              const double err = carried_len > 0 ? std::max(0.0, (points.col(q) - from).norm() - l) : e;
              if (err > tol) continue;
              bool dup = false;
              for (int s2 = 0; s2 < step; ++s2) dup = dup || cur.points[s2] == q;
              if (dup) continue;
              any = true;
              cur.points[step] = q;
              extend(step + 1, points.col(q), 0.0, score + err);
            }
            cur.points[step] = -1;
            // The marker may be missing (not triangulated).
            extend(step + 1, from, l, score + tol);
            (void)any;
          };
      cur = ChainCandidate();
      const Eigen::Vector3d anchor = anchor_pos(ch.markers[0]);
      bool labelled_anchor = false;
      for (int m = 0; m < 6; ++m) labelled_anchor |= kTorsoMarkers[m] == ch.markers[0] && t.label[m] >= 0;
      if (labelled_anchor) {
        extend(1, anchor, 0.0, 0.0);
      } else {
        // The torso did not find the anchor (a shoulder moved by its
        // clavicle): any free point near where the rigid torso puts it.
        for (int q = 0; q < n; ++q) {
          const double d = (points.col(q) - anchor).norm();
          if (used[q] || d > kAnchorRadiusTolerances * tol) continue;
          cur.points[0] = q;
          extend(1, points.col(q), 0.0, 0.5 * d);
        }
        cur.points[0] = -1;
        extend(1, anchor, 0.0, tol);
      }
      std::stable_sort(list.begin(), list.end(),
                       [](const ChainCandidate& a, const ChainCandidate& b) { return a.score < b.score; });
      if (list.size() > 12) list.resize(12);
    }
    // The disjoint combination of lowest total score.
    std::array<int, 5> pick{}, best_pick{};
    double best_total = std::numeric_limits<double>::infinity();
    std::function<void(int, double)> combine = [&](int c, double total) {
      if (total >= best_total) return;
      if (c == 5) {
        best_total = total;
        best_pick = pick;
        return;
      }
      for (int k = 0; k < static_cast<int>(cands[c].size()); ++k) {
        const ChainCandidate& cc = cands[c][k];
        bool clash = false;
        for (int s2 = 0; s2 < kChains[c].length; ++s2) {
          const int q = cc.points[s2];
          if (q >= 0 && used[q]) clash = true;
        }
        if (clash) continue;
        for (int s2 = 0; s2 < kChains[c].length; ++s2) {
          if (cc.points[s2] >= 0) used[cc.points[s2]] = true;
        }
        pick[c] = k;
        combine(c + 1, total + cc.score);
        for (int s2 = 0; s2 < kChains[c].length; ++s2) {
          if (cc.points[s2] >= 0) used[cc.points[s2]] = false;
        }
      }
    };
    combine(0, 0.0);
    if (!std::isfinite(best_total)) continue;
    Eigen::Matrix3Xd target = MarkerTrack::AbsentFrame();
    for (int m = 0; m < 6; ++m) {
      if (t.label[m] >= 0) target.col(kTorsoMarkers[m]) = points.col(t.label[m]);
    }
    for (int c = 0; c < 5; ++c) {
      const ChainCandidate& cc = cands[c][best_pick[c]];
      for (int s2 = 0; s2 < kChains[c].length; ++s2) {
        if (cc.points[s2] >= 0) target.col(kChains[c].markers[s2]) = points.col(cc.points[s2]);
      }
    }
    out.push_back(target);
  }
  return out;
}

bool TriangulationOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(epipolar_threshold_px > 0.0)) return fail("epipolar_threshold_px must be > 0");
  if (!(reprojection_threshold_px > 0.0)) return fail("reprojection_threshold_px must be > 0");
  if (min_views < 2) return fail("min_views must be >= 2");
  if (!(merge_distance_m >= 0.0)) return fail("merge_distance_m must be >= 0");
  return true;
}

std::vector<TriangulatedPoint> TriangulateDetections(const Rig& rig, const Detections& detections, int frame,
                                                     const TriangulationOptions& options) {
  SWARMCAP_CHECK(detections.num_views() == rig.num_cameras());
  SWARMCAP_CHECK(frame >= 0 && frame < detections.num_frames());
  FrameObservations obs;
  obs.SetRig(rig);
  obs.set_nearest_grid(false);  // (NearestWithin only)
  obs.SetFrame(detections, frame);
  return TriangulateDetections(obs, options);
}

std::vector<TriangulatedPoint> TriangulateDetections(const FrameObservations& obs, const TriangulationOptions& options) {
  const int nv = obs.num_views();
  // The frame's undistorted detections and every pair's epipolar distance
  // come from obs (FrameObservations::SetFrame made them for the likelihood).
  std::vector<Matrix34d> proj(nv);
  for (int v = 0; v < nv; ++v) {
    const std::array<double, 12>& p = obs.projection(v);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) proj[v](r, c) = p[4 * r + c];
    }
  }
  auto px = [&](int v, int k) -> Eigen::Vector2d { return obs.undistorted(v).col(k); };
  const double thr = options.reprojection_threshold_px;
  const double epi2 = options.epipolar_threshold_px * options.epipolar_threshold_px;
  // The detection of view v nearest to the projection of x (undistorted)
  // within the reprojection threshold, or -1.
  auto support = [&](int v, const Eigen::Vector3d& x, double* d2_out) {
    Eigen::Vector2d p;
    if (!obs.Project(v, x, &p)) return -1;
    return obs.NearestWithin(v, p, thr, d2_out);
  };

  struct Candidate {
    TriangulatedPoint point;
    std::vector<std::pair<int, int>> used;  // (view, detection) it explains
  };
  std::vector<Candidate> candidates;
  std::vector<Matrix34d> sel_proj;
  std::vector<Eigen::Vector2d> sel_px;
  // The supporting detection of each view (-1 none) of every pair match
  // retriangulated so far, nv entries each. A real marker matches in every
  // pair of the views that see it, and those matches mostly find the same
  // supports: the same retriangulation and the same candidate, which the
  // selection below would drop as explaining nothing new (the first of
  // them kept or dropped, every copy of it is too). Each support set is
  // retriangulated once: the same points, a fraction of the DLTs.
  std::vector<int> support_sets;
  std::unordered_multimap<uint64_t, int> support_index;  // hash -> set number
  std::vector<int> sel_key(static_cast<size_t>(nv));
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      for (int ka = 0; ka < obs.num_detections(i); ++ka) {
        for (int kb = 0; kb < obs.num_detections(j); ++kb) {
          if (obs.PairDistance2(i, ka, j, kb) > epi2) continue;
          const TriangulationResult t = TriangulateDltPair(proj[i], proj[j], px(i, ka), px(j, kb));
          if (!t.ok || !t.in_front_of_all) continue;
          // Every view that has a detection where the point projects.
          sel_proj.clear();
          sel_px.clear();
          uint64_t hash = 1469598103934665603ull;  // FNV-1a over the supports
          for (int v = 0; v < nv; ++v) {
            double d2 = 0;
            const int k = support(v, t.point_world, &d2);
            sel_key[static_cast<size_t>(v)] = k;
            hash = (hash ^ static_cast<uint64_t>(static_cast<uint32_t>(k))) * 1099511628211ull;
            if (k < 0) continue;
            sel_proj.push_back(proj[v]);
            sel_px.push_back(px(v, k));
          }
          if (static_cast<int>(sel_proj.size()) < options.min_views) continue;
          bool seen = false;
          for (auto [it, end] = support_index.equal_range(hash); it != end && !seen; ++it) {
            seen = std::equal(sel_key.begin(), sel_key.end(), support_sets.begin() + static_cast<long>(it->second) * nv);
          }
          if (seen) continue;
          support_index.emplace(hash, static_cast<int>(support_sets.size() / static_cast<size_t>(nv)));
          support_sets.insert(support_sets.end(), sel_key.begin(), sel_key.end());
          const TriangulationResult all = TriangulateDlt(sel_proj, sel_px);
          if (!all.ok || !all.in_front_of_all) continue;
          // Keep it when enough views still agree.
          Candidate c;
          double sum2 = 0;
          for (int v = 0; v < nv; ++v) {
            double d2 = 0;
            const int k = support(v, all.point_world, &d2);
            if (k < 0) continue;
            sum2 += d2;
            c.used.emplace_back(v, k);
          }
          const int views = static_cast<int>(c.used.size());
          if (views < options.min_views) continue;
          c.point.position = all.point_world;
          c.point.views = views;
          c.point.rms_px = std::sqrt(sum2 / views);
          candidates.push_back(std::move(c));
        }
      }
    }
  }
  // Most-supported, most-consistent first. A detection is the image of one
  // point: a candidate with fewer than two detections that no better point
  // explains is a ghost (or the same point found from another view pair)
  // and is dropped, as is one within merge_distance_m of a kept point. (Two
  // markers that coincide in one view may share that detection.)
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.point.views != b.point.views) return a.point.views > b.point.views;
    return a.point.rms_px < b.point.rms_px;
  });
  std::vector<std::vector<bool>> taken(nv);
  for (int v = 0; v < nv; ++v) taken[v].assign(obs.num_detections(v), false);
  std::vector<TriangulatedPoint> out;
  const double merge2 = options.merge_distance_m * options.merge_distance_m;
  for (const Candidate& c : candidates) {
    int fresh = 0;
    for (const auto& [v, k] : c.used) fresh += !taken[v][k];
    bool reject = fresh < 2;
    for (const TriangulatedPoint& o : out) reject = reject || (o.position - c.point.position).squaredNorm() <= merge2;
    if (reject) continue;
    for (const auto& [v, k] : c.used) taken[v][k] = true;
    out.push_back(c.point);
    out.back().support = c.used;
  }
  return out;
}

Eigen::Matrix3Xd PointPositions(const std::vector<TriangulatedPoint>& points) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = points[i].position;
  return m;
}

}  // namespace swarmcap
