// Calibration fits (fits.hpp): still segments, six-position accelerometer least squares,
// magnetometer ellipsoid, and the split into the paper's max/min plus a correction.
#include "ahrs/cal/fits.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace ahrs::cal {
namespace {

using host::Error;
using host::Expected;

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr const char* kAxis = "xyz";

Matrix3d to_eigen(const Matrix3& m) {
  Matrix3d e;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e(i, j) = m[i][j];
  }
  return e;
}
Matrix3 from_eigen(const Matrix3d& e) {
  Matrix3 m{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i][j] = e(i, j);
  }
  return m;
}
Vector3d to_eigen(const Vector3& v) { return {v[0], v[1], v[2]}; }
Vector3 from_eigen(const Vector3d& v) { return {v[0], v[1], v[2]}; }

std::string label(int axis, bool down) {
  return std::string(down ? "+" : "-") + kAxis[axis] + (down ? " down" : " up");
}

// Window statistics of channels [first, first + 3).
struct WindowStats {
  std::array<double, kChannelCount> mean{};
  std::array<double, kChannelCount> std{};
};

WindowStats window_stats(const std::vector<RawSample>& s, std::size_t begin, std::size_t n) {
  WindowStats w;
  std::array<double, kChannelCount> sum{}, sumsq{};
  for (std::size_t k = begin; k < begin + n; ++k) {
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      const double v = s[k].codes[c];
      sum[c] += v;
      sumsq[c] += v * v;
    }
  }
  for (std::size_t c = 0; c < kChannelCount; ++c) {
    w.mean[c] = sum[c] / static_cast<double>(n);
    w.std[c] = std::sqrt(std::max(0.0, sumsq[c] / static_cast<double>(n) - w.mean[c] * w.mean[c]));
  }
  return w;
}

}  // namespace

double accel_noise_codes(const std::vector<RawSample>& samples, std::size_t window) {
  const std::size_t w = std::max<std::size_t>(window, 2);
  std::vector<double> stds;
  for (std::size_t begin = 0; begin + w <= samples.size(); begin += w) {
    const WindowStats ws = window_stats(samples, begin, w);
    stds.push_back(std::max({ws.std[0], ws.std[1], ws.std[2]}));
  }
  if (stds.empty()) return 0.0;
  const auto q = stds.begin() + static_cast<std::ptrdiff_t>(stds.size() / 4);
  std::nth_element(stds.begin(), q, stds.end());
  return *q;
}

double still_threshold_codes(double noise_codes, double floor) {
  return std::max(floor, kStillNoiseFactor * noise_codes);
}

std::vector<StillSegment> find_still_segments(const std::vector<RawSample>& samples,
                                              const StillSegmentConfig& cfg) {
  std::vector<StillSegment> out;
  const std::size_t w = std::max<std::size_t>(cfg.window, 2);
  std::array<double, kChannelCount> seg_sum{};
  std::size_t seg_begin = 0, seg_windows = 0;
  auto close = [&](std::size_t end) {
    if (seg_windows >= std::max<std::size_t>(cfg.min_windows, 1)) {
      StillSegment s;
      const double n = static_cast<double>(seg_windows);
      for (std::size_t c = 0; c < kChannelCount; ++c) s.mean[c] = seg_sum[c] / n;
      s.begin = seg_begin;
      s.end = end;
      out.push_back(s);
    }
    seg_sum = {};
    seg_windows = 0;
  };
  for (std::size_t begin = 0; begin + w <= samples.size(); begin += w) {
    const WindowStats ws = window_stats(samples, begin, w);
    bool still = true;
    for (std::size_t c = 0; c < 3; ++c) still = still && ws.std[c] <= cfg.max_std_codes;
    if (cfg.max_gyro_std_codes > 0) {
      for (std::size_t c = 3; c < 6; ++c) still = still && ws.std[c] <= cfg.max_gyro_std_codes;
    }
    if (!still) {
      close(begin);
      continue;
    }
    if (seg_windows > 0) {
      double dist = 0;
      for (std::size_t c = 0; c < 3; ++c) {
        dist =
            std::max(dist, std::fabs(ws.mean[c] - seg_sum[c] / static_cast<double>(seg_windows)));
      }
      if (dist > cfg.merge_codes) close(begin);
    }
    if (seg_windows == 0) seg_begin = begin;
    for (std::size_t c = 0; c < kChannelCount; ++c) seg_sum[c] += ws.mean[c];
    ++seg_windows;
  }
  close(samples.size() - samples.size() % w);
  return out;
}

Expected<std::vector<AccelPosition>> label_positions(const std::vector<Vector3>& codes,
                                                     double max_tilt_deg) {
  if (codes.size() < 6) {
    return Error{"six-position fit: found " + std::to_string(codes.size()) +
                 " still positions, need at least 6 (each axis down and up)"};
  }
  Vector3d lo = to_eigen(codes[0]), hi = lo;
  for (const auto& c : codes) {
    lo = lo.cwiseMin(to_eigen(c));
    hi = hi.cwiseMax(to_eigen(c));
  }
  const Vector3d mid = (hi + lo) / 2, half = (hi - lo) / 2;
  for (int i = 0; i < 3; ++i) {
    if (half[i] < 1.0) {
      return Error{std::string("six-position fit: accel ") + kAxis[i] +
                   " does not change between positions (was it ever pointed down and up?)"};
    }
  }
  const double min_cos = std::cos(max_tilt_deg * M_PI / 180.0);
  std::vector<AccelPosition> out;
  std::array<int, 6> seen{};
  for (std::size_t k = 0; k < codes.size(); ++k) {
    const Vector3d u = (to_eigen(codes[k]) - mid).cwiseQuotient(half);
    int axis = 0;
    u.cwiseAbs().maxCoeff(&axis);
    if (std::fabs(u[axis]) < min_cos * u.norm()) {
      return Error{"six-position fit: position " + std::to_string(k + 1) + " is more than " +
                   std::to_string(static_cast<int>(max_tilt_deg)) +
                   " deg away from every axis; hold each axis straight down or up"};
    }
    AccelPosition p;
    p.codes = codes[k];
    p.axis = axis;
    p.down = u[axis] > 0;
    ++seen[static_cast<std::size_t>(2 * axis + (p.down ? 1 : 0))];
    out.push_back(p);
  }
  std::string missing;
  for (int i = 0; i < 6; ++i) {
    if (seen[static_cast<std::size_t>(i)] == 0) {
      missing += (missing.empty() ? "" : ", ") + label(i / 2, (i % 2) == 1);
    }
  }
  if (!missing.empty()) return Error{"six-position fit: missing positions: " + missing};
  return out;
}

Expected<AffineModel> fit_accel_six_position(const std::vector<AccelPosition>& positions,
                                             double g_mps2, bool misalignment) {
  std::array<int, 6> seen{};
  for (const auto& p : positions) {
    if (p.axis < 0 || p.axis > 2) return Error{"six-position fit: unlabelled position"};
    ++seen[static_cast<std::size_t>(2 * p.axis + (p.down ? 1 : 0))];
  }
  for (int i = 0; i < 6; ++i) {
    if (seen[static_cast<std::size_t>(i)] == 0) {
      return Error{"six-position fit: missing position " + label(i / 2, (i % 2) == 1)};
    }
  }
  const auto n = static_cast<Eigen::Index>(positions.size());
  // Codes normalised for conditioning: c' = (c - 32768) / 8192.
  constexpr double kC0 = 32768.0, kCs = 8192.0;
  Eigen::MatrixXd cn(n, 3);
  Eigen::MatrixXd target(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& p = positions[static_cast<std::size_t>(k)];
    for (int i = 0; i < 3; ++i) {
      cn(k, i) = (p.codes[static_cast<std::size_t>(i)] - kC0) / kCs;
      target(k, i) = (i == p.axis) ? (p.down ? g_mps2 : -g_mps2) : 0.0;
    }
  }
  Matrix3d tn = Matrix3d::Zero();  // v = tn c' + bn
  Vector3d bn = Vector3d::Zero();
  for (int r = 0; r < 3; ++r) {
    if (misalignment) {
      Eigen::MatrixXd a(n, 4);
      a.leftCols(3) = cn;
      a.col(3).setOnes();
      const Eigen::Vector4d x = a.colPivHouseholderQr().solve(target.col(r));
      tn.row(r) = x.head<3>().transpose();
      bn[r] = x[3];
    } else {
      Eigen::MatrixXd a(n, 2);
      a.col(0) = cn.col(r);
      a.col(1).setOnes();
      const Eigen::Vector2d x = a.colPivHouseholderQr().solve(target.col(r));
      tn(r, r) = x[0];
      bn[r] = x[1];
    }
  }
  // Back to codes: v = tn (c - kC0) / kCs + bn.
  const Matrix3d t = tn / kCs;
  const Vector3d b = bn - t * Vector3d::Constant(kC0);
  double ss = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Vector3d c = to_eigen(positions[static_cast<std::size_t>(k)].codes);
    ss += (t * c + b - target.row(k).transpose()).squaredNorm();
  }
  AffineModel m;
  m.matrix = from_eigen(t);
  m.offset = from_eigen(b);
  m.rms_residual = std::sqrt(ss / (3.0 * static_cast<double>(n)));
  m.points = positions.size();
  if (!t.allFinite() || !b.allFinite()) return Error{"six-position fit: singular system"};
  return m;
}

namespace {

// Magnetometer codes normalised for conditioning: x = (c - mu) / sigma, one row per point.
struct NormalisedPoints {
  Vector3d mu = Vector3d::Zero();
  double sigma = 0;
  Eigen::MatrixXd x;
};

NormalisedPoints normalise(const std::vector<Vector3>& codes) {
  NormalisedPoints p;
  const std::size_t count = codes.size();
  for (const auto& c : codes) p.mu += to_eigen(c);
  p.mu /= static_cast<double>(count);
  for (const auto& c : codes) p.sigma += (to_eigen(c) - p.mu).squaredNorm();
  p.sigma = std::sqrt(p.sigma / static_cast<double>(count));
  if (!(p.sigma > 0.5)) return p;  // the caller refuses it: the codes do not change
  const auto n = static_cast<Eigen::Index>(count);
  p.x.resize(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) {
    p.x.row(k) = ((to_eigen(codes[static_cast<std::size_t>(k)]) - p.mu) / p.sigma).transpose();
  }
  return p;
}

// An ellipsoid |W (x - centre)| = field in normalised coordinates, W symmetric.
struct Ellipsoid {
  Matrix3d w;
  Vector3d centre;
};

// Algebraic least squares: p^T [x^2 y^2 z^2 2xy 2xz 2yz 2x 2y 2z] = 1, then W = field sqrt(A).
Expected<Ellipsoid> algebraic_fit(const Eigen::MatrixXd& x, double field) {
  const Eigen::Index n = x.rows();
  Eigen::MatrixXd d(n, 9);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double a = x(k, 0), b = x(k, 1), c = x(k, 2);
    d.row(k) << a * a, b * b, c * c, 2 * a * b, 2 * a * c, 2 * b * c, 2 * a, 2 * b, 2 * c;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(d, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  if (sv[8] < 1e-6 * sv[0]) {
    return Error{
        "ellipsoid fit: the points do not span an ellipsoid (rotate the board through "
        "all orientations, not only in one plane)"};
  }
  const Eigen::VectorXd p = svd.solve(Eigen::VectorXd::Ones(n));
  Matrix3d m;
  m << p[0], p[3], p[4], p[3], p[1], p[5], p[4], p[5], p[2];
  const Vector3d u(p[6], p[7], p[8]);
  const Vector3d o = -m.ldlt().solve(u);
  const double kk = 1.0 + o.dot(m * o);
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(m / kk);
  if (es.info() != Eigen::Success || !(es.eigenvalues().minCoeff() > 0)) {
    return Error{
        "ellipsoid fit: the solution is not an ellipsoid (too few orientations or a "
        "disturbed sweep)"};
  }
  // W' = field * sqrt(A), symmetric; in normalised coordinates.
  const Matrix3d w = field * es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() *
                     es.eigenvectors().transpose();
  return Ellipsoid{w, o};
}

// Residuals r_k = |W (x_k - o)| - field and, when `jac` is given, their Jacobian with respect
// to o (3 columns) and the upper triangle of the symmetric W (6 columns).
void geometric_residuals(const Eigen::MatrixXd& x, double field, const Ellipsoid& e,
                         Eigen::VectorXd* r, Eigen::MatrixXd* jac) {
  for (Eigen::Index k = 0; k < x.rows(); ++k) {
    const Vector3d dx = x.row(k).transpose() - e.centre;
    const Vector3d y = e.w * dx;
    const double ny = std::max(y.norm(), 1e-12);
    (*r)[k] = ny - field;
    if (jac == nullptr) continue;
    const Eigen::RowVector3d g = y.transpose() / ny;
    jac->block<1, 3>(k, 0) = -g * e.w;
    int col = 3;
    for (int a = 0; a < 3; ++a) {
      for (int b = a; b < 3; ++b) {
        double v = y[a] * dx[b];
        if (a != b) v += y[b] * dx[a];
        (*jac)(k, col++) = v / ny;
      }
    }
  }
}

// `e` moved by lambda * step (step: 3 centre components, then W's upper triangle).
Ellipsoid stepped(const Ellipsoid& e, const Eigen::VectorXd& step, double lambda) {
  Ellipsoid c{e.w, e.centre + lambda * step.head<3>()};
  int col = 3;
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      c.w(a, b) += lambda * step[col];
      if (a != b) c.w(b, a) += lambda * step[col];
      ++col;
    }
  }
  return c;
}

// Gauss-Newton on the geometric residual with step halving; returns the final cost (sum r^2).
double refine(const Eigen::MatrixXd& x, double field, int iterations, Ellipsoid& e) {
  const Eigen::Index n = x.rows();
  Eigen::VectorXd r(n);
  Eigen::MatrixXd jac(n, 9);
  geometric_residuals(x, field, e, &r, nullptr);
  double cost = r.squaredNorm();
  for (int it = 0; it < iterations; ++it) {
    geometric_residuals(x, field, e, &r, &jac);
    const Eigen::VectorXd step = jac.colPivHouseholderQr().solve(-r);
    if (!step.allFinite()) break;
    double lambda = 1.0;
    bool improved = false;
    for (int half = 0; half < 10 && !improved; ++half, lambda *= 0.5) {
      const Ellipsoid c = stepped(e, step, lambda);
      Eigen::VectorXd rc(n);
      geometric_residuals(x, field, c, &rc, nullptr);
      if (rc.squaredNorm() < cost) {
        improved = true;
        const double rel = (cost - rc.squaredNorm()) / std::max(cost, 1e-300);
        cost = rc.squaredNorm();
        e = c;
        if (rel < 1e-12) it = iterations;
      }
    }
    if (!improved) break;
  }
  return cost;
}

}  // namespace

Expected<AffineModel> fit_mag_ellipsoid(const std::vector<Vector3>& mag_codes,
                                        const EllipsoidFitConfig& cfg) {
  const std::size_t count = mag_codes.size();
  const std::size_t need = std::max<std::size_t>(cfg.min_points, 9);
  if (count < need) {
    return Error{"ellipsoid fit: " + std::to_string(count) + " points, need at least " +
                 std::to_string(need) + " from a sweep through many orientations"};
  }
  const NormalisedPoints p = normalise(mag_codes);
  if (!(p.sigma > 0.5)) return Error{"ellipsoid fit: the magnetometer codes do not change"};
  auto e = algebraic_fit(p.x, cfg.field_gauss);
  if (!e) return e.error();
  const double cost = refine(p.x, cfg.field_gauss, cfg.gauss_newton_iterations, *e);
  // Back to codes: v = W' (x' - o') with x' = (c - mu) / sigma.
  const Matrix3d wc = e->w / p.sigma;
  const Vector3d oc = p.mu + p.sigma * e->centre;
  Eigen::SelfAdjointEigenSolver<Matrix3d> check(wc);
  if (!(check.eigenvalues().minCoeff() > 0)) {
    return Error{"ellipsoid fit: the refined solution is not an ellipsoid"};
  }
  AffineModel model;
  model.matrix = from_eigen(wc);
  model.offset = from_eigen(Vector3d(-wc * oc));
  model.rms_residual = std::sqrt(cost / static_cast<double>(count));
  model.points = count;
  return model;
}

Expected<PaperSplit> to_paper_and_correction(const AffineModel& model, double reference,
                                             Sensor sensor,
                                             const std::array<std::array<int, 3>, 3>& mounting) {
  const char* name = sensor == Sensor::kAccel ? "accel" : "mag";
  const Matrix3d t = to_eigen(model.matrix);
  const Vector3d b = to_eigen(model.offset);
  if (std::fabs(t.determinant()) < 1e-300 || !t.allFinite()) {
    return Error{std::string(name) + ": singular model"};
  }
  const Vector3d null = -t.inverse() * b;  // the codes where v = 0
  const double ref_micro = std::round(reference * 1e6);
  if (!(ref_micro >= 1) || ref_micro > kReferenceMaxMicro) {
    return Error{std::string(name) + ": reference " + std::to_string(reference) + " out of range"};
  }
  PaperSplit out;
  Matrix3d s_inv = Matrix3d::Zero();
  Vector3d null_q;
  for (int i = 0; i < 3; ++i) {
    const double d = t(i, i);
    if (!(d > 0)) {
      return Error{std::string(name) + " " + kAxis[i] +
                   ": the fitted scale is not positive (axis wired reversed? the paper's "
                   "convention needs axis-down = max; flip it with the mounting matrix)"};
    }
    const double half_span = reference / d;
    const double mx = std::round(null[i] + half_span), mn = std::round(null[i] - half_span);
    if (mn < 0 || mx > 65535 || mx <= mn) {
      return Error{std::string(name) + " " + kAxis[i] + ": fitted max/min " + std::to_string(mx) +
                   "/" + std::to_string(mn) + " outside the code range 0..65535"};
    }
    out.max[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(mx);
    out.min[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(mn);
    auto p = compute_range_channel(out.max[static_cast<std::size_t>(i)],
                                   out.min[static_cast<std::size_t>(i)],
                                   static_cast<std::uint32_t>(ref_micro));
    if (!p) return Error{std::string(name) + ": " + p.status().str()};
    s_inv(i, i) = 1.0 / p->scale_per_code();
    null_q[i] = p->null_codes();
  }
  Matrix3d pm;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      pm(i, j) = mounting[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  }
  pm *= paper_sign(sensor);
  out.correction.matrix = from_eigen(Matrix3d(pm * t * s_inv * pm.transpose()));
  out.correction.offset = from_eigen(Vector3d(pm * (t * null_q + b)));
  return out;
}

Vector3 zero_codes(const AffineModel& model) {
  const Vector3d o = -(to_eigen(model.matrix).inverse() * to_eigen(model.offset));
  return from_eigen(o);
}

}  // namespace ahrs::cal
