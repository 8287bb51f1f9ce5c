// The paper's filter: eq. (16) Jacobian vs numerical differentiation, eq. (9) transition, eq. (17).
#include <gtest/gtest.h>

#include <random>

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"
#include "sensor_sim.hpp"

using namespace ahrs::est;
using ahrs::est::sim::kDeg;

TEST(PaperJacobian, GivenRandomStates_ThenAnalyticEq16MatchesCentralDifferences) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector4d q = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized();
    if (std::abs(PaperFilter::h(q)(1)) > 80 * kDeg) continue;  // away from the singularity
    const Eigen::Matrix<double, 3, 4> ha = PaperFilter::jacobian(q);
    Eigen::Matrix<double, 3, 4> hn;
    const double e = 1e-6;
    for (int j = 0; j < 4; ++j) {
      Eigen::Vector4d qp = q, qm = q;
      qp(j) += e;
      qm(j) -= e;
      Eigen::Vector3d d = PaperFilter::h(qp) - PaperFilter::h(qm);
      d(0) = wrap_pi(d(0));
      d(2) = wrap_pi(d(2));
      hn.col(j) = d / (2 * e);
    }
    EXPECT_LT((ha - hn).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + ha.cwiseAbs().maxCoeff())) << q;
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

TEST(PaperModel, GivenUnitQuaternion_ThenEq17EqualsEulerAnglesAndEq9IsQuaternionRate) {
  const Eigen::Vector3d rpy(20 * kDeg, -35 * kDeg, 170 * kDeg);
  const Eigen::Quaterniond q = quat_from_euler_zyx(rpy);
  const Eigen::Vector3d hq = PaperFilter::h(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()));
  EXPECT_NEAR((hq - rpy).norm(), 0.0, 1e-12);
  // Eq. (9): 1/2 Omega(w) q == 1/2 q (x) [0, w].
  const Eigen::Vector3d w(0.3, -0.2, 0.5);
  const Eigen::Vector4d qv(q.w(), q.x(), q.y(), q.z());
  const Eigen::Vector4d lhs = 0.5 * PaperFilter::omega(w) * qv;
  const Eigen::Quaterniond rhs = q * Eigen::Quaterniond(0, w.x(), w.y(), w.z());
  EXPECT_NEAR((lhs - 0.5 * Eigen::Vector4d(rhs.w(), rhs.x(), rhs.y(), rhs.z())).norm(), 0, 1e-12);
}

TEST(PaperModel, GivenAccelAndMag_ThenEulerMeasurementMatchesTruthWithDeclination) {
  const Eigen::Vector3d rpy(-15 * kDeg, 25 * kDeg, -120 * kDeg);
  const Eigen::Quaterniond q = quat_from_euler_zyx(rpy);
  const Eigen::Matrix3d ct = q.toRotationMatrix().transpose();
  const double decl = 5 * kDeg;
  // Magnetic north lies at true azimuth +decl.
  const Eigen::Vector3d m_n(0.25 * std::cos(decl), 0.25 * std::sin(decl), 0.43);
  const Eigen::Vector3d z =
      PaperFilter::measure_euler(ct * Eigen::Vector3d(0, 0, -9.81), ct * m_n, true, decl);
  EXPECT_NEAR((z - rpy).norm(), 0.0, 1e-9);
}
