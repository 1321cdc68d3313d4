#include "core/geo/scan_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/Dense>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"

namespace railcm::geo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr long long kMinPoints = 1000;
constexpr double kMaxScanExtent = 100.0;  // m, in any scanner axis after the outliers are removed
constexpr double kEdgeBin = 0.005;          // m, bins along the track for the edge lines
constexpr double kEdgeTolerance = 0.0003;   // m, an edge bin on the line
constexpr double kFlangewayMin = 0.020;     // m, edge receding at least this far ahead of the tip
constexpr double kStretchMin = 0.20;
constexpr double kNearEnough = 0.0003;      // m, a grid node this close to a point has data        // m, length of the receded edge ahead of the tip

// 1. Points with too few neighbours within the radius (3D cell hash of the radius' size).
void remove_outliers(const PointCloud& in, double radius, int min_neighbours, PointCloud& out) {
  const size_t n = in.size();
  // Clamped: a finite point 1e300 m away must not overflow the index (the key keeps 21 bits of
  // it anyway; cells that share a key are told apart by the distance test).
  auto cell = [radius](double v) { return clamped_cast<long long>(std::floor(v / radius), -(1LL << 40), 1LL << 40); };
  auto key = [](long long i, long long j, long long k) {
    return (std::uint64_t(i & 0x1FFFFF) << 42) | (std::uint64_t(j & 0x1FFFFF) << 21) | std::uint64_t(k & 0x1FFFFF);
  };
  std::vector<std::uint64_t> keys(n);
  for (size_t p = 0; p < n; ++p) keys[p] = key(cell(in.x[p]), cell(in.y[p]), cell(in.z[p]));
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t(0));
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return keys[a] < keys[b]; });
  // Occupied cells as a sorted list (key, first, end) searched by bisection.
  struct Cell {
    std::uint64_t key;
    size_t first, end;
  };
  std::vector<Cell> cells;
  for (size_t a = 0; a < n;) {
    size_t b = a;
    while (b < n && keys[order[b]] == keys[order[a]]) ++b;
    cells.push_back({keys[order[a]], a, b});
    a = b;
  }
  auto find = [&cells](std::uint64_t k) -> const Cell* {
    const auto it = std::lower_bound(cells.begin(), cells.end(), k, [](const Cell& c, std::uint64_t v) { return c.key < v; });
    return it != cells.end() && it->key == k ? &*it : nullptr;
  };
  const double r2 = radius * radius;
  out = PointCloud();
  for (size_t p = 0; p < n; ++p) {
    const long long ci = cell(in.x[p]), cj = cell(in.y[p]), ck = cell(in.z[p]);
    int count = 0;
    for (long long di = -1; di <= 1 && count < min_neighbours; ++di)
      for (long long dj = -1; dj <= 1 && count < min_neighbours; ++dj)
        for (long long dk = -1; dk <= 1 && count < min_neighbours; ++dk) {
          const Cell* c = find(key(ci + di, cj + dj, ck + dk));
          if (!c) continue;
          for (size_t q = c->first; q < c->end; ++q) {
            const size_t o = order[q];
            if (o == p) continue;
            const double dx = in.x[o] - in.x[p], dy = in.y[o] - in.y[p], dz = in.z[o] - in.z[p];
            if (dx * dx + dy * dy + dz * dz <= r2 && ++count >= min_neighbours) break;
          }
        }
    if (count >= min_neighbours) {
      out.x.push_back(in.x[p]);
      out.y.push_back(in.y[p]);
      out.z.push_back(in.z[p]);
    }
  }
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

// Line y = a + b x through the bins as an envelope: the most bins within kEdgeTolerance and
// (almost) none beyond it on the outside (d = sign * (y - line) < 0 is outside).
struct EdgeLine {
  double a = 0, b = 0;
  bool ok = false;
};

EdgeLine envelope_line(const std::vector<double>& x, const std::vector<double>& y, double sign) {
  EdgeLine best;
  const size_t n = x.size();
  if (n < 20) return best;
  long long best_score = std::numeric_limits<long long>::min();
  const size_t step = std::max<size_t>(1, n / 120);
  for (size_t i = 0; i < n; i += step)
    for (size_t j = i + 10; j < n; j += step) {
      const double b = (y[j] - y[i]) / (x[j] - x[i]);
      const double a = y[i] - b * x[i];
      long long inliers = 0, outside = 0;
      for (size_t k = 0; k < n; ++k) {
        const double d = sign * (y[k] - (a + b * x[k]));
        if (std::abs(d) < kEdgeTolerance) ++inliers;
        else if (d < -2 * kEdgeTolerance) ++outside;
      }
      const long long score = inliers - 10 * outside;
      if (score > best_score) {
        best_score = score;
        best = {a, b, true};
      }
    }
  // Least squares over the inliers.
  for (int pass = 0; pass < 2 && best.ok; ++pass) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
    for (size_t k = 0; k < n; ++k) {
      const double d = sign * (y[k] - (best.a + best.b * x[k]));
      if (std::abs(d) >= kEdgeTolerance) continue;
      sx += x[k];
      sy += y[k];
      sxx += x[k] * x[k];
      sxy += x[k] * y[k];
      ++m;
    }
    const double det = m * sxx - sx * sx;
    if (m < 10 || !(std::abs(det) > 0)) break;
    best.b = (m * sxy - sx * sy) / det;
    best.a = (sy - best.b * sx) / m;
  }
  return best;
}

// The nose tip along an edge line: the end of a stretch of at least kStretchMin where the edge
// has receded inwards by more than kFlangewayMin (the wing rail diverging ahead of the nose),
// followed by edge bins on the line again (the nose's straight running edge).
struct TipCandidate {
  bool ok = false;
  double x = 0;         // bin coordinate of the first bin back on the line
  double direction = 0; // +1: the tip follows the stretch towards increasing bin x
  double stretch = 0;   // m
};

TipCandidate find_tip(const std::vector<double>& x, const std::vector<double>& d) {
  TipCandidate best;
  const size_t n = x.size();
  for (int dir = -1; dir <= 1; dir += 2) {
    for (size_t s = 0; s < n; ++s) {
      // Bin s on the line, the bins before it (in direction dir) receded.
      if (std::abs(d[s]) >= kEdgeTolerance * 2) continue;
      const long long step = dir > 0 ? -1 : 1;
      const long long k = (long long)s + step;
      // The first bin back on the line: the one before it is off the line.
      if (k < 0 || k >= (long long)n || std::abs(d[size_t(k)]) < kEdgeTolerance * 2) continue;
      double far = x[size_t(std::clamp<long long>(k, 0, (long long)n - 1))];
      long long m = k;
      int misses = 0;
      std::vector<double> receded;
      while (m >= 0 && m < (long long)n) {
        if (d[size_t(m)] > 0.005) {
          receded.push_back(d[size_t(m)]);
          far = x[size_t(m)];
          misses = 0;
        } else if (std::abs(d[size_t(m)]) < kEdgeTolerance * 2 || ++misses > 10) {
          break;  // back on the line: a hole in the nose, not the flangeway, was crossed
        }
        m += step;
      }
      const double stretch = std::abs(far - x[s]);
      if (receded.empty() || stretch < kStretchMin) continue;
      // The receded edge is deep right before the tip (the flangeway plus the nose width).
      double near_depth = 0;
      for (size_t q = 0; q < std::min<size_t>(receded.size(), 4); ++q) near_depth = std::max(near_depth, receded[q]);
      if (near_depth < kFlangewayMin) continue;
      if (stretch > best.stretch) best = {true, x[s], double(dir), stretch};
    }
  }
  return best;
}

// NaN-aware centred moving average of `w` samples over a strided sequence; keeps NaN where the
// input is NaN, and needs at least half the window present.
void moving_average(float* v, size_t n, size_t stride, int half, std::vector<double>& sum, std::vector<int>& count,
                    std::vector<float>& tmp) {
  sum.assign(n + 1, 0.0);
  count.assign(n + 1, 0);
  tmp.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float value = v[i * stride];
    tmp[i] = value;
    const bool ok = !std::isnan(value);
    sum[i + 1] = sum[i] + (ok ? value : 0.0);
    count[i + 1] = count[i] + (ok ? 1 : 0);
  }
  const int need = half + 1;
  for (size_t i = 0; i < n; ++i) {
    if (std::isnan(tmp[i])) continue;
    const size_t lo = i >= size_t(half) ? i - size_t(half) : 0, hi = std::min(n, i + size_t(half) + 1);
    const int c = count[hi] - count[lo];
    v[i * stride] = c >= need ? float((sum[hi] - sum[lo]) / c) : std::numeric_limits<float>::quiet_NaN();
  }
}

// A fixed-seed generator of hypotheses (splitmix64): the same cloud gives the same frame.
std::uint64_t next_random(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Top of rail as the highest extended plane of the cloud, w = pa + pb u + pc v in the principal
// frame (u along the scan, v across, w up). A trimmed fit around a quantile of the heights is
// drawn to the lowered nose top when that covers much of the scan (a nose lowered over most of
// the scanned length tilted such a fit by 15 mrad): the nose top is itself nearly a plane.
// Hypotheses through three points of the upper heights are kept only if almost nothing of the
// cloud lies above them, the one with most points on it wins, and least squares on its points
// refines it.
Status fit_top_of_rail(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w,
                       double& pa, double& pb, double& pc) {
  constexpr int kHypotheses = 400;
  constexpr double kOnPlane = 0.00015;     // m, a point on the hypothesis (about 4 sigma of scanner noise)
  constexpr double kAbove = 0.0003;        // m, a point above it
  constexpr double kAboveShare = 0.002;    // at most this share of the cloud may lie above
  const size_t n = u.size();
  const double level = quantile(w, 0.7);
  std::vector<size_t> upper;
  for (size_t p = 0; p < n; ++p)
    if (w[p] >= level) upper.push_back(p);
  std::vector<double> uu, vu;
  for (const size_t p : upper) {
    uu.push_back(u[p]);
    vu.push_back(v[p]);
  }
  // Triangles smaller than 2 % of the upper layer's extent define a plane poorly.
  const double min_det = 0.02 * (quantile(uu, 0.95) - quantile(uu, 0.05)) * (quantile(vu, 0.95) - quantile(vu, 0.05));
  const size_t stride = std::max<size_t>(1, n / 20000);
  std::vector<size_t> sample;
  for (size_t p = 0; p < n; p += stride) sample.push_back(p);
  const size_t above_max = size_t(kAboveShare * double(sample.size()));
  std::uint64_t state = 20190604;
  long long best = -1;
  for (int h = 0; h < kHypotheses && !upper.empty(); ++h) {
    const size_t i = upper[next_random(state) % upper.size()], j = upper[next_random(state) % upper.size()],
                 k = upper[next_random(state) % upper.size()];
    const double det = (u[j] - u[i]) * (v[k] - v[i]) - (u[k] - u[i]) * (v[j] - v[i]);
    if (!(std::abs(det) > min_det)) continue;
    Eigen::Matrix3d A;
    A << 1.0, u[i], v[i], 1.0, u[j], v[j], 1.0, u[k], v[k];
    const Eigen::Vector3d c = A.partialPivLu().solve(Eigen::Vector3d(w[i], w[j], w[k]));
    long long on = 0;
    size_t above = 0;
    for (const size_t p : sample) {
      const double r = w[p] - (c(0) + c(1) * u[p] + c(2) * v[p]);
      if (r > kAbove && ++above > above_max) break;
      if (std::abs(r) <= kOnPlane) ++on;
    }
    if (above > above_max || on <= best) continue;
    best = on;
    pa = c(0);
    pb = c(1);
    pc = c(2);
  }
  if (best < 0) return Status::Error("no recognisable crossing: no flat top of rail found");
  for (const double band : {0.0002, 0.0001, 0.0001}) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b(0, 0, 0);
    long long m = 0;
    for (size_t p = 0; p < n; ++p) {
      if (std::abs(w[p] - (pa + pb * u[p] + pc * v[p])) > band) continue;
      const Eigen::Vector3d f(1.0, u[p], v[p]);
      A += f * f.transpose();
      b += f * w[p];
      ++m;
    }
    if (m < kMinPoints) return Status::Error("no recognisable crossing: no flat top of rail found");
    const Eigen::Vector3d c = A.ldlt().solve(b);
    pa = c(0);
    pb = c(1);
    pc = c(2);
  }
  return Status::Ok();
}

}  // namespace

Status process_scan(const PointCloud& cloud, const ScanOptions& o, ScanResult& out) {
  out = ScanResult();
  out.points = (long long)cloud.size();
  if (cloud.size() == 0) return Status::Error("the point cloud has no points");
  if (cloud.size() < size_t(kMinPoints))
    return Status::Error("the point cloud has " + std::to_string(cloud.size()) + " points; a crossing scan needs at least " +
                         std::to_string(kMinPoints));
  if (!(o.outlier_radius > 0) || o.outlier_min_neighbours < 1 || !(o.grid_dx > 0) || !(o.grid_dy > 0) ||
      !(o.max_gap > 0) || !(o.lateral_window >= 0) || !(o.longitudinal_window >= 0) || !(o.station > 0) ||
      !(o.y_end > o.y_begin) || !(o.max_lateral_slope > 0))
    return Status::Error("scan options out of range");
  for (size_t p = 0; p < cloud.size(); ++p)
    if (!std::isfinite(cloud.x[p]) || !std::isfinite(cloud.y[p]) || !std::isfinite(cloud.z[p]))
      return Status::Error("point " + std::to_string(p) + " is not finite");

  // 1. Outliers.
  PointCloud kept;
  remove_outliers(cloud, o.outlier_radius, o.outlier_min_neighbours, kept);
  out.outliers = out.points - (long long)kept.size();
  if (kept.size() < size_t(kMinPoints))
    return Status::Error("only " + std::to_string(kept.size()) + " of " + std::to_string(cloud.size()) +
                         " points are not outliers (tolerance " + fmt_num(o.outlier_radius) + " m): not a surface scan");
  const size_t n = kept.size();
  // A crossing scan spans a few metres. Points kilometres apart (a scan in mm read as m, or a
  // cluster of stray points) would make the covariance below overflow to inf or NaN.
  for (const std::vector<double>* axis : {&kept.x, &kept.y, &kept.z}) {
    const auto [lo, hi] = std::minmax_element(axis->begin(), axis->end());
    if (!(*hi - *lo <= kMaxScanExtent))
      return Status::Error("the points span " + fmt_num(*hi - *lo) + " m along the scanner's " +
                           std::string(1, "xyz"[axis == &kept.x ? 0 : axis == &kept.y ? 1 : 2]) +
                           " axis; a crossing scan spans a few metres (at most " + fmt_num(kMaxScanExtent) +
                           " m): wrong unit, or stray points?");
  }

  // 2a. Principal axes: e0 along the scan, e2 its normal.
  Eigen::Vector3d centre(0, 0, 0);
  for (size_t p = 0; p < n; ++p) centre += Eigen::Vector3d(kept.x[p], kept.y[p], kept.z[p]);
  centre /= double(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t p = 0; p < n; ++p) {
    const Eigen::Vector3d d = Eigen::Vector3d(kept.x[p], kept.y[p], kept.z[p]) - centre;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(n));
  Eigen::Vector3d e0 = eig.eigenvectors().col(2), e1 = eig.eigenvectors().col(1), e2 = eig.eigenvectors().col(0);
  const double length_sd = std::sqrt(std::max(0.0, eig.eigenvalues()(2)));
  if (length_sd * std::sqrt(12.0) < 0.8)
    return Status::Error("no recognisable crossing: the cloud is about " + fmt_num(length_sd * std::sqrt(12.0)) +
                         " m long, a crossing scan covers at least 0.8 m");
  std::vector<double> u(n), v(n), w(n);
  for (size_t p = 0; p < n; ++p) {
    const Eigen::Vector3d d = Eigen::Vector3d(kept.x[p], kept.y[p], kept.z[p]) - centre;
    u[p] = d.dot(e0);
    v[p] = d.dot(e1);
    w[p] = d.dot(e2);
  }
  // Up: the running surface is a top with edges and a lowered nose tip below it, so heights
  // are skewed downwards.
  double m3 = 0;
  for (size_t p = 0; p < n; ++p) m3 += w[p] * w[p] * w[p];
  if (m3 > 0) {
    e2 = -e2;
    e1 = -e1;  // keep (e0, e1, e2) right-handed
    for (size_t p = 0; p < n; ++p) {
      w[p] = -w[p];
      v[p] = -v[p];
    }
  }

  // 2b. Top of rail: the highest extended plane (fit_top_of_rail).
  double pa = 0, pb = 0, pc = 0;  // w = pa + pb u + pc v
  RAILCM_RETURN_IF_ERROR(fit_top_of_rail(u, v, w, pa, pb, pc));
  // The plane's frame: normal nz, in-plane axes nx (along e0) and ny.
  Eigen::Vector3d nz = (e2 - pb * e0 - pc * e1).normalized();
  Eigen::Vector3d nx = (e0 - nz * nz.dot(e0)).normalized();
  Eigen::Vector3d ny = nz.cross(nx);
  const Eigen::Vector3d plane_origin = centre + pa * e2;
  std::vector<double> px(n), py(n), pz(n);
  double x_min = std::numeric_limits<double>::max(), x_max = -x_min;
  for (size_t p = 0; p < n; ++p) {
    const Eigen::Vector3d d = Eigen::Vector3d(kept.x[p], kept.y[p], kept.z[p]) - plane_origin;
    px[p] = d.dot(nx);
    py[p] = d.dot(ny);
    pz[p] = d.dot(nz);
    x_min = std::min(x_min, px[p]);
    x_max = std::max(x_max, px[p]);
  }

  // 2c. Lateral edges per bin (second-lowest / second-highest point), the gauge line as an
  // envelope line of one of them, and the nose tip on it.
  const int bins = int((x_max - x_min) / kEdgeBin) + 1;
  std::vector<double> lo1(size_t(bins), kNaN), lo2(size_t(bins), kNaN), hi1(size_t(bins), kNaN), hi2(size_t(bins), kNaN);
  for (size_t p = 0; p < n; ++p) {
    const size_t k = size_t(std::min(bins - 1, int((px[p] - x_min) / kEdgeBin)));
    const double y = py[p];
    if (!(y >= lo1[k])) {
      lo2[k] = lo1[k];
      lo1[k] = y;
    } else if (!(y >= lo2[k])) {
      lo2[k] = y;
    }
    if (!(y <= hi1[k])) {
      hi2[k] = hi1[k];
      hi1[k] = y;
    } else if (!(y <= hi2[k])) {
      hi2[k] = y;
    }
  }
  struct Side {
    double sign;
    EdgeLine line;
    TipCandidate tip;
  };
  Side sides[2] = {{+1.0, {}, {}}, {-1.0, {}, {}}};
  for (Side& side : sides) {
    std::vector<double> bx, by;
    for (int k = 0; k < bins; ++k) {
      const double e = side.sign > 0 ? lo2[size_t(k)] : hi2[size_t(k)];
      if (std::isnan(e)) continue;
      bx.push_back(x_min + (k + 0.5) * kEdgeBin);
      by.push_back(e);
    }
    side.line = envelope_line(bx, by, side.sign);
    if (!side.line.ok) continue;
    std::vector<double> d(bx.size());
    for (size_t k = 0; k < bx.size(); ++k) d[k] = side.sign * (by[k] - (side.line.a + side.line.b * bx[k]));
    side.tip = find_tip(bx, d);
  }
  const Side* gauge = nullptr;
  for (const Side& side : sides)
    if (side.tip.ok && (!gauge || side.tip.stretch > gauge->tip.stretch)) gauge = &side;
  if (!gauge)
    return Status::Error("no recognisable crossing: no nose tip found (no straight running edge that resumes after a "
                         "flangeway of at least " + fmt_num(kFlangewayMin) + " m)");

  // Track axes in the plane: x along the gauge line towards the heel, y away from the gauge
  // line into the crossing (towards the wheel's field side), z up.
  const double slope = gauge->line.b;
  const double cs = 1.0 / std::sqrt(1.0 + slope * slope), sn = slope * cs;
  const double xd = gauge->tip.direction;
  const double yd = gauge->sign;
  // Along-line coordinate xi and offset from the line eta (positive into the crossing).
  auto along = [&](double x, double y) { return xd * (x * cs + y * sn); };
  auto across = [&](double x, double y) { return yd * ((y - (gauge->line.a + slope * x)) * cs); };
  // Refine the tip: the first points of the nose within 8 mm of the gauge line near the
  // coarse tip.
  const double coarse = along(gauge->tip.x, gauge->line.a + slope * gauge->tip.x);
  std::vector<double> first;
  for (size_t p = 0; p < n; ++p) {
    const double xi = along(px[p], py[p]), eta = across(px[p], py[p]);
    if (eta >= 0.0 && eta < 0.008 && std::abs(xi - coarse) < 0.04) first.push_back(xi);
  }
  if (first.size() < 10) return Status::Error("no recognisable crossing: no nose surface at the nose tip");
  std::sort(first.begin(), first.end());
  const double xi_tip = first[2];

  // Track coordinates of every point; the transform for the record.
  const Eigen::Vector3d track_x = xd * (cs * nx + sn * ny);
  const Eigen::Vector3d track_y = yd * (-sn * nx + cs * ny);
  std::vector<double> tx(n), ty(n), tz(n);
  double lateral_yaw = 0;
  double tx_min = std::numeric_limits<double>::max(), tx_max = -tx_min;
  for (size_t p = 0; p < n; ++p) {
    tx[p] = along(px[p], py[p]) - xi_tip;
    ty[p] = o.gauge_line_y + across(px[p], py[p]);
    tz[p] = pz[p];
    tx_min = std::min(tx_min, tx[p]);
    tx_max = std::max(tx_max, tx[p]);
  }
  // Lateral reference: the edge line above locates the last points of the gauge-side flank,
  // which a scan samples coarsely. The gauge corner is located instead where its surface passes
  // `gauge_reference_depth` below the head's flat top, a lateral position fixed by the rail
  // head's gauge-corner radius, in bins where that top is flat; a line through those positions
  // corrects the lateral offset and the yaw.
  {
    const double depth = o.gauge_reference_depth;
    const int ref_bins = int((tx_max - tx_min) / kEdgeBin) + 1;
    std::vector<std::vector<size_t>> in_bin(static_cast<size_t>(ref_bins));
    for (size_t p = 0; p < n; ++p) {
      const double eta = ty[p] - o.gauge_line_y;
      if (eta < -0.002 || eta > 0.020) continue;
      in_bin[size_t(std::min(ref_bins - 1, int((tx[p] - tx_min) / kEdgeBin)))].push_back(p);
    }
    std::vector<double> rx, ry;
    for (int k = 0; k < ref_bins; ++k) {
      const auto& pts = in_bin[size_t(k)];
      // The head's top: points 10..20 mm from the gauge line, flat (within 0.3 mm between their
      // 10th and 90th percentiles), at ToR or below it where the nose is lowered (a nose lowered
      // over the whole scan leaves no bins at ToR behind the tip); the corner is located at
      // `depth` below that local top.
      std::vector<double> top;
      for (size_t p : pts)
        if (ty[p] - o.gauge_line_y > 0.010) top.push_back(tz[p]);
      if (top.size() < 20 || quantile(top, 0.9) - quantile(top, 0.1) > 0.0003) continue;
      const double level = quantile(top, 0.5);
      double sy = 0, sz = 0, syy = 0, syz = 0, m = 0, sx = 0;
      for (size_t p : pts) {
        if (std::abs(tz[p] - level + depth) > 0.0008 || ty[p] - o.gauge_line_y > 0.010) continue;
        sy += ty[p];
        sz += tz[p];
        syy += ty[p] * ty[p];
        syz += ty[p] * tz[p];
        sx += tx[p];
        ++m;
      }
      const double det = m * syy - sy * sy;
      if (m < 8 || !(det > 0)) continue;
      const double beta = (m * syz - sy * sz) / det, alpha = (sz - beta * sy) / m;
      if (!(beta > 0.3)) continue;  // the corner rises into the head
      rx.push_back(sx / m);
      ry.push_back((level - depth - alpha) / beta);
    }
    if (rx.size() < 20)
      return Status::Error("no recognisable crossing: the gauge corner of nose and wing rail was not found at " +
                           fmt_num(depth) + " m below the top of rail");
    // Trimmed least squares: y_ref = c0 + c1 x.
    // Started from the median (bins where the diverging wing rail crosses the strip are few
    // and far off).
    double c0 = quantile(ry, 0.5), c1 = 0;
    for (int pass = 0; pass < 4; ++pass) {
      std::vector<double> res;
      for (size_t k = 0; k < rx.size(); ++k) res.push_back(std::abs(ry[k] - (c0 + c1 * rx[k])));
      const double limit = std::max(5e-5, 3 * quantile(res, 0.5));
      double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
      for (size_t k = 0; k < rx.size(); ++k) {
        if (res[k] > limit) continue;
        sx += rx[k];
        sy += ry[k];
        sxx += rx[k] * rx[k];
        sxy += rx[k] * ry[k];
        ++m;
      }
      const double det = m * sxx - sx * sx;
      if (m < 10 || !(det > 0)) break;
      c1 = (m * sxy - sx * sy) / det;
      c0 = (sy - c1 * sx) / m;
    }
    const double target = o.gauge_line_y + o.gauge_reference_offset;
    // y_new = y - (c0 + c1 x - target): a small shear, to first order the rotation by -c1.
    for (size_t p = 0; p < n; ++p) {
      const double xo = tx[p], yo = ty[p];
      tx[p] = xo + c1 * (yo - o.gauge_line_y);
      ty[p] = yo - (c0 + c1 * xo - target);
    }
    lateral_yaw = c1;
    tx_min = *std::min_element(tx.begin(), tx.end());
    tx_max = *std::max_element(tx.begin(), tx.end());
  }
  {
    // track = R (scanner - origin): rows of R are the track axes in scanner coordinates.
    const Eigen::Vector3d track_x2 = (track_x + lateral_yaw * track_y).normalized();
    const Eigen::Vector3d track_y2 = (track_y - lateral_yaw * track_x).normalized();
    const Eigen::Vector3d axes[3] = {track_x2, track_y2, nz};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out.rotation[size_t(i * 3 + j)] = axes[i](j);
    // The scanner point of the track origin (nose tip on the gauge line at top of rail).
    Eigen::Matrix3d R;
    R << track_x2.transpose(), track_y2.transpose(), nz.transpose();
    // Solve track(q) = 0 for q: tx = 0, ty = gauge_line_y, tz = 0 there, so
    // R (q - origin) = (0, 0, 0) gives origin = q; find q by one point's offset.
    const Eigen::Vector3d p0(kept.x[0], kept.y[0], kept.z[0]);
    const Eigen::Vector3d t0(tx[0], ty[0], tz[0]);
    const Eigen::Vector3d origin = p0 - R.transpose() * t0;
    for (int i = 0; i < 3; ++i) out.origin[size_t(i)] = origin(i);
  }

  // 3. Nearest neighbour onto the grid, row by row.
  const double x_first = std::ceil(tx_min / o.grid_dx) * o.grid_dx;
  // Node counts in double first: a stray point 1e30 m away (or a grid step of 1e-300 m) must
  // give the limit's error, not an int overflow.
  const double nx_nodes = std::floor((tx_max - x_first) / o.grid_dx) + 1;
  const double ny_nodes = std::floor((o.y_end - o.y_begin) / o.grid_dy + 1e-9) + 1;
  if (!(nx_nodes >= 100)) return Status::Error("no recognisable crossing: the scan covers too little track length");
  if (!(nx_nodes * ny_nodes <= 2e7))
    return Status::Error("the scan is " + fmt_num(tx_max - tx_min) + " m long and " + fmt_num(o.y_end - o.y_begin) +
                         " m wide at grid steps of " + fmt_num(o.grid_dx) + " m x " + fmt_num(o.grid_dy) +
                         " m: over the grid limit of 2e7 nodes");
  const int nx_grid = int(nx_nodes), ny_grid = int(ny_nodes);
  std::vector<size_t> by_x(n);
  std::iota(by_x.begin(), by_x.end(), size_t(0));
  std::sort(by_x.begin(), by_x.end(), [&](size_t a, size_t b) { return tx[a] < tx[b]; });
  std::vector<float> grid(size_t(nx_grid) * size_t(ny_grid), std::numeric_limits<float>::quiet_NaN());
  const double gap2 = o.max_gap * o.max_gap;
  size_t window_begin = 0;
  std::vector<size_t> candidates;
  for (int i = 0; i < nx_grid; ++i) {
    const double xg = x_first + i * o.grid_dx;
    while (window_begin < n && tx[by_x[window_begin]] < xg - o.max_gap) ++window_begin;
    candidates.clear();
    for (size_t q = window_begin; q < n && tx[by_x[q]] <= xg + o.max_gap; ++q) candidates.push_back(by_x[q]);
    std::sort(candidates.begin(), candidates.end(), [&](size_t a, size_t b) { return ty[a] < ty[b]; });
    size_t lo = 0;
    for (int j = 0; j < ny_grid; ++j) {
      const double yg = o.y_begin + j * o.grid_dy;
      while (lo < candidates.size() && ty[candidates[lo]] < yg - o.max_gap) ++lo;
      double best = gap2;
      float value = std::numeric_limits<float>::quiet_NaN();
      // A gap is bridged only between data on both sides (in x and in y): no extrapolation
      // beyond the edge of the data except to the nearest point's immediate neighbourhood.
      unsigned sides = 0;
      for (size_t q = lo; q < candidates.size() && ty[candidates[q]] <= yg + o.max_gap; ++q) {
        const size_t c = candidates[q];
        const double dx = tx[c] - xg, dy = ty[c] - yg, d2 = dx * dx + dy * dy;
        if (d2 > gap2) continue;
        sides |= (dx <= 0 ? 1u : 2u) | (dy <= 0 ? 4u : 8u);
        if (d2 <= best) {
          best = d2;
          value = float(tz[c]);
        }
      }
      if (sides != 15u && best > kNearEnough * kNearEnough) value = std::numeric_limits<float>::quiet_NaN();
      grid[size_t(i) * size_t(ny_grid) + size_t(j)] = value;
    }
  }

  // 4. Flanks (steeper than max_lateral_slope over a 2 mm lateral baseline) are not running
  // surface: removed before smoothing so that they do not leak into it, then two decoupled
  // moving averages.
  {
    const int half = std::max(1, int(std::lround(0.001 / o.grid_dy)));
    std::vector<float> row(static_cast<size_t>(ny_grid));
    for (int i = 0; i < nx_grid; ++i) {
      float* g = &grid[size_t(i) * size_t(ny_grid)];
      std::copy(g, g + ny_grid, row.begin());
      for (int j = 0; j < ny_grid; ++j) {
        if (std::isnan(row[size_t(j)])) continue;
        const int a = std::max(0, j - half), b = std::min(ny_grid - 1, j + half);
        // The widest baseline with data at both ends.
        int ja = a, jb = b;
        while (ja < j && std::isnan(row[size_t(ja)])) ++ja;
        while (jb > j && std::isnan(row[size_t(jb)])) --jb;
        if (jb - ja < half) continue;
        const double dzdy = (row[size_t(jb)] - row[size_t(ja)]) / ((jb - ja) * o.grid_dy);
        if (std::abs(dzdy) > o.max_lateral_slope) g[j] = std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  {
    std::vector<double> sum;
    std::vector<int> count;
    std::vector<float> tmp;
    const int half_y = int(std::lround(0.5 * o.lateral_window / o.grid_dy));
    const int half_x = int(std::lround(0.5 * o.longitudinal_window / o.grid_dx));
    if (half_y > 0)
      for (int i = 0; i < nx_grid; ++i) moving_average(&grid[size_t(i) * size_t(ny_grid)], size_t(ny_grid), 1, half_y, sum, count, tmp);
    if (half_x > 0)
      for (int j = 0; j < ny_grid; ++j) moving_average(&grid[size_t(j)], size_t(nx_grid), size_t(ny_grid), half_x, sum, count, tmp);
  }

  // 5. Profiles every `station` m where the longitudinal window fits.
  const double margin = 0.5 * o.longitudinal_window;
  const long long s_first = (long long)std::ceil((x_first + margin) / o.station - 1e-9);
  const long long s_last = (long long)std::floor((x_first + (nx_grid - 1) * o.grid_dx - margin) / o.station + 1e-9);
  if (s_last - s_first < 50) return Status::Error("no recognisable crossing: fewer than 50 profiles along the scan");
  CrossingProfiles& prof = out.profiles;
  prof.y0 = o.y_begin;
  prof.dy = o.grid_dy;
  prof.ny = ny_grid;
  const int slope_half = std::max(1, int(std::lround(0.0005 / o.grid_dy)));
  for (long long s = s_first; s <= s_last; ++s) {
    const double xs = double(s) * o.station;
    const int i = int(std::lround((xs - x_first) / o.grid_dx));
    prof.x.push_back(xs);
    const float* row = &grid[size_t(i) * size_t(ny_grid)];
    const size_t base = prof.z.size();
    prof.z.insert(prof.z.end(), row, row + ny_grid);
    for (int j = 0; j < ny_grid; ++j) {
      const int a = j - slope_half, b = j + slope_half;
      if (a < 0 || b >= ny_grid || std::isnan(row[a]) || std::isnan(row[b])) {
        if (a < 0 || b >= ny_grid) continue;
        // At the edge of the data: a one-sided slope.
        const float c = row[j];
        if (std::isnan(c)) continue;
        const double one = !std::isnan(row[a]) ? (c - row[a]) / (slope_half * o.grid_dy)
                           : !std::isnan(row[b]) ? (row[b] - c) / (slope_half * o.grid_dy) : 0.0;
        if (std::abs(one) > o.max_lateral_slope) prof.z[base + size_t(j)] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      const double dzdy = (row[b] - row[a]) / (2 * slope_half * o.grid_dy);
      if (std::abs(dzdy) > o.max_lateral_slope) prof.z[base + size_t(j)] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  const int stations = prof.stations();

  // The nose/wing split: the flangeway's centre line, fitted to the first wide gap after the
  // gauge line in the profiles behind the tip.
  std::vector<double> gx, gy;
  const int min_gap = int(0.010 / o.grid_dy);
  const int j_gauge = int(std::lround((o.gauge_line_y - o.y_begin) / o.grid_dy));
  for (int s = 0; s < stations; ++s) {
    if (prof.x[size_t(s)] < 0.02) continue;
    const float* row = &prof.z[size_t(s) * size_t(ny_grid)];
    int j = std::max(0, j_gauge);
    while (j < ny_grid && std::isnan(row[j])) ++j;  // to the nose
    bool found = false;
    while (j < ny_grid && !found) {
      while (j < ny_grid && !std::isnan(row[j])) ++j;
      const int start = j;
      while (j < ny_grid && std::isnan(row[j])) ++j;
      if (j < ny_grid && j - start >= min_gap) {
        gx.push_back(prof.x[size_t(s)]);
        gy.push_back(o.y_begin + 0.5 * (start + j - 1) * o.grid_dy);
        found = true;
      } else if (j >= ny_grid) {
        break;
      }
    }
  }
  double sa = kNaN, sb = kNaN;
  {
    // RANSAC-like: the line through two gap centres that most others lie within 1.5 mm of.
    long long best = -1;
    const size_t m = gx.size();
    const size_t step = std::max<size_t>(1, m / 80);
    for (size_t i = 0; i < m; i += step)
      for (size_t j = i + 5; j < m; j += step) {
        const double b = (gy[j] - gy[i]) / (gx[j] - gx[i]);
        const double a = gy[i] - b * gx[i];
        long long count = 0;
        for (size_t k = 0; k < m; ++k) count += std::abs(gy[k] - (a + b * gx[k])) < 0.0015;
        if (count > best) {
          best = count;
          sa = a;
          sb = b;
        }
      }
    if (best < 20 || !(sb > 0))
      return Status::Error("no recognisable crossing: no flangeway found between nose and wing rail behind the nose tip");
    double sx = 0, sy = 0, sxx = 0, sxy = 0, c = 0;
    for (size_t k = 0; k < m; ++k) {
      if (std::abs(gy[k] - (sa + sb * gx[k])) >= 0.0015) continue;
      sx += gx[k];
      sy += gy[k];
      sxx += gx[k] * gx[k];
      sxy += gx[k] * gy[k];
      ++c;
    }
    const double det = c * sxx - sx * sx;
    if (det > 0) {
      sb = (c * sxy - sx * sy) / det;
      sa = (sy - sb * sx) / c;
    }
    out.crossing_ratio = sb > 0 ? 1.0 / sb : 0.0;
  }
  prof.split_y.resize(size_t(stations));
  out.station_coverage.resize(size_t(stations));
  // Each profile's lateral extent with data; -1 for a profile with none.
  std::vector<int> data_first(size_t(stations), -1), data_last(size_t(stations), -1);
  for (int s = 0; s < stations; ++s) {
    const float* row = &prof.z[size_t(s) * size_t(ny_grid)];
    for (int j = 0; j < ny_grid; ++j)
      if (!std::isnan(row[j])) {
        if (data_first[size_t(s)] < 0) data_first[size_t(s)] = j;
        data_last[size_t(s)] = j;
      }
  }
  // The scanned surface's extent at a station: its own, widened to the median extent of the
  // profiles within kCoverageWindow stations, so that a hole reaching a profile's end (or a
  // profile with no data at all) counts as missing. The rails' edges move smoothly with x
  // (the flare is a straight line), and the median over a symmetric window follows a straight
  // line; a hole reaching fewer than half of the window's profiles (under about 0.1 m long)
  // does not move the median.
  constexpr int kCoverageWindow = 10;
  std::vector<int> near_first, near_last;
  long long covered = 0, expected = 0;
  for (int s = 0; s < stations; ++s) {
    const double xs = prof.x[size_t(s)];
    const double split = xs >= 0.0 ? sa + sb * xs : kNaN;
    prof.split_y[size_t(s)] = split;
    const float* row = &prof.z[size_t(s) * size_t(ny_grid)];
    near_first.clear(), near_last.clear();
    for (int t = std::max(0, s - kCoverageWindow); t <= std::min(stations - 1, s + kCoverageWindow); ++t)
      if (data_first[size_t(t)] >= 0) near_first.push_back(data_first[size_t(t)]), near_last.push_back(data_last[size_t(t)]);
    int from = data_first[size_t(s)], to = data_last[size_t(s)];
    if (!near_first.empty()) {
      const auto mid = near_first.size() / 2;
      std::nth_element(near_first.begin(), near_first.begin() + std::ptrdiff_t(mid), near_first.end());
      std::nth_element(near_last.begin(), near_last.begin() + std::ptrdiff_t(mid), near_last.end());
      from = from >= 0 ? std::min(from, near_first[mid]) : near_first[mid];
      to = std::max(to, near_last[mid]);
    }
    long long have = 0, span = 0;
    if (from >= 0) {
      // The flangeway (the gap around the split) is not running surface.
      int g0 = ny_grid, g1 = -1;
      if (std::isfinite(split)) {
        const int js = int(std::lround((split - o.y_begin) / o.grid_dy));
        if (js >= 0 && js < ny_grid && std::isnan(row[js])) {
          g0 = js;
          g1 = js;
          while (g0 > 0 && std::isnan(row[g0 - 1])) --g0;
          while (g1 < ny_grid - 1 && std::isnan(row[g1 + 1])) ++g1;
        }
      }
      for (int j = from; j <= to; ++j) {
        if (j >= g0 && j <= g1) continue;
        ++span;
        have += !std::isnan(row[j]);
      }
    }
    out.station_coverage[size_t(s)] = span ? double(have) / double(span) : 0.0;
    covered += have;
    expected += span;
  }
  out.coverage = expected ? double(covered) / double(expected) : 0.0;
  return prof.validate();
}

}  // namespace railcm::geo
