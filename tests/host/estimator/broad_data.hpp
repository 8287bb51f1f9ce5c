// Test-only reader of the BROAD trials (../shared/data/broad/*.csv.gz) and BROAD's error metric.
// The product's reader lives in host/io; this small one keeps the estimator tests independent.
#pragma once

#include <zlib.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "ahrs/est/filters.hpp"
#include "ahrs/est/frames.hpp"

namespace ahrs::est::sim {

struct BroadTrial {
  std::string name;
  std::vector<ImuSample> samples;
  std::vector<Eigen::Quaterniond> gt;  ///< sensor -> ENU; NaN where tracking was lost
  std::vector<bool> valid;
};

inline std::filesystem::path broad_dir() {
  return std::filesystem::path(AHRS_SOURCE_DIR) / ".." / "shared" / "data" / "broad";
}

inline std::vector<std::filesystem::path> broad_files() {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(broad_dir(), ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 7 && n.ends_with(".csv.gz")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Reads one trial; returns false when the file is missing or malformed.
inline bool read_broad(const std::filesystem::path& p, BroadTrial& t) {
  gzFile f = gzopen(p.string().c_str(), "rb");
  if (!f) return false;
  t.name = p.filename().string();
  t.name.resize(t.name.size() - 7);
  std::vector<char> line(4096);
  if (!gzgets(f, line.data(), static_cast<int>(line.size()))) {
    gzclose(f);
    return false;
  }
  // Header: t,ax,ay,az,gx,gy,gz,mx,my,mz,qw,qx,qy,qz,valid (checked by name).
  const char* want[] = {"t",  "ax", "ay", "az", "gx", "gy", "gz",   "mx",
                        "my", "mz", "qw", "qx", "qy", "qz", "valid"};
  int col[15];
  {
    std::vector<std::string> names;
    std::string cur;
    for (const char* c = line.data(); *c && *c != '\n' && *c != '\r'; ++c) {
      if (*c == ',') {
        names.push_back(cur);
        cur.clear();
      } else {
        cur += *c;
      }
    }
    names.push_back(cur);
    for (int i = 0; i < 15; ++i) {
      col[i] = -1;
      for (size_t j = 0; j < names.size(); ++j)
        if (names[j] == want[i]) col[i] = static_cast<int>(j);
      if (col[i] < 0) {
        gzclose(f);
        return false;
      }
    }
  }
  double v[32];
  while (gzgets(f, line.data(), static_cast<int>(line.size()))) {
    const char* c = line.data();
    int n = 0;
    while (n < 32) {
      char* end = nullptr;
      v[n++] = std::strtod(c, &end);
      if (end == c) v[n - 1] = std::nan("");
      c = std::strchr(end, ',');
      if (!c) break;
      ++c;
    }
    ImuSample s;
    s.t_s = v[col[0]];
    s.accel_mps2 = {v[col[1]], v[col[2]], v[col[3]]};
    s.gyro_radps = {v[col[4]], v[col[5]], v[col[6]]};
    s.mag = {v[col[7]], v[col[8]], v[col[9]]};
    t.samples.push_back(s);
    t.gt.emplace_back(v[col[10]], v[col[11]], v[col[12]], v[col[13]]);
    t.valid.push_back(v[col[14]] == 1.0);
  }
  gzclose(f);
  return !t.samples.empty();
}

/// The 2-fold split of the ten development trials (docs/evaluation.md), stratified so that each
/// half has three undisturbed trials (a slow and a fast rotation or combined motion, and a
/// translation) and two disturbed ones (one of them a magnet):
///   A: 01 slow rotation, 06 fast rotation, 15 fast translation, 24 tapping, 28 stationary magnet
///   B: 04 slow rotation with breaks, 10 slow translation, 21 fast combined, 26 phone vibration,
///      32 attached magnet.
/// Returns 'A', 'B', or 0 for a trial outside the ten (its name must start with the number).
inline char broad_fold(const std::string& trial_name) {
  const std::string n = trial_name.substr(0, 2);
  for (const char* a : {"01", "06", "15", "24", "28"})
    if (n == a) return 'A';
  for (const char* b : {"04", "10", "21", "26", "32"})
    if (n == b) return 'B';
  return 0;
}

struct BroadErrors {
  double total_deg = 0, heading_deg = 0, inclination_deg = 0;
  std::size_t rows = 0;
};

/// BROAD's metric: q_diff = q_est (x) q_gt^-1 in ENU; RMSE over valid rows with finite gt.
inline BroadErrors broad_errors(const std::vector<Eigen::Quaterniond>& est_enu,
                                const BroadTrial& t) {
  double st = 0, sh = 0, si = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    if (!t.valid[i] || !t.gt[i].coeffs().allFinite()) continue;
    const Eigen::Quaterniond d = est_enu[i].normalized() * t.gt[i].normalized().conjugate();
    const double w = std::abs(d.w()), z = std::abs(d.z());
    const double tot = 2.0 * std::acos(std::min(1.0, w));
    const double head = 2.0 * std::atan2(z, w);
    const double inc = 2.0 * std::acos(std::min(1.0, std::sqrt(w * w + z * z)));
    st += tot * tot;
    sh += head * head;
    si += inc * inc;
    ++n;
  }
  const double k = 180.0 / kPi;
  BroadErrors e;
  e.rows = n;
  if (n) {
    e.total_deg = std::sqrt(st / n) * k;
    e.heading_deg = std::sqrt(sh / n) * k;
    e.inclination_deg = std::sqrt(si / n) * k;
  }
  return e;
}

/// Runs a filter over a trial and returns BROAD's errors.
inline BroadErrors run_broad(AnyFilter& f, const BroadTrial& t) {
  std::vector<Eigen::Quaterniond> out;
  out.reserve(t.samples.size());
  for (const auto& s : t.samples) out.push_back(ned_to_enu(f.update(s).q_nb));
  return broad_errors(out, t);
}

}  // namespace ahrs::est::sim
