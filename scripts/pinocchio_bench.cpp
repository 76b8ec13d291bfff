// Timing of Pinocchio's RNEA, CRBA, Coriolis matrix and ABA on the model files that
// `cargo run --release -p robot --example kernel_bench -- --models DIR` writes, for
// scripts/bench-pinocchio.sh. Built header-only against the pin wheel's headers.
//
// Usage: pinocchio_bench [--rounds R] [--ms T] FILE.model...
// Prints one line per model and kernel, `pinocchio MODEL KERNEL NS` (median over R rounds of
// the mean ns per call of a batch lasting about T ms), after checking that Pinocchio's results
// at the file's state agree with the sfc-tune results stored in it (relative 1e-9).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"

using Clock = std::chrono::steady_clock;
using pinocchio::Data;
using pinocchio::Model;

// Keeps the compiler from discarding a result or hoisting a call out of the timing loop.
template <typename T> inline void keep(T const &x) { asm volatile("" : : "r,m"(x) : "memory"); }
template <typename T> inline void clobber(T &x) { asm volatile("" : "+r,m"(x) : : "memory"); }

struct Case {
  std::string name;
  int n = 0;
  Model model;
  std::map<std::string, std::vector<double>> rows;
};

static std::vector<double> take(std::map<std::string, std::vector<std::vector<double>>> &m,
                                const std::string &key, size_t i) {
  if (m[key].size() <= i) {
    std::fprintf(stderr, "model file: missing '%s' line %zu\n", key.c_str(), i);
    std::exit(2);
  }
  return m[key][i];
}

static Case load(const char *path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", path);
    std::exit(2);
  }
  Case c;
  std::map<std::string, std::vector<std::vector<double>>> lines;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "model") {
      ss >> c.name >> c.n;
      continue;
    }
    std::vector<double> xs;
    double x;
    while (ss >> x) xs.push_back(x);
    lines[key].push_back(xs);
  }
  auto g = take(lines, "gravity", 0);
  c.model.gravity.linear() << g[0], g[1], g[2];
  c.model.gravity.angular().setZero();
  pinocchio::JointIndex parent = 0;
  for (int i = 0; i < c.n; ++i) {
    auto r = take(lines, "rotation", i), p = take(lines, "translation", i),
         a = take(lines, "axis", i), m = take(lines, "mass", i), com = take(lines, "com", i),
         in3 = take(lines, "inertia", i);
    Eigen::Matrix3d rot;
    rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    pinocchio::SE3 placement(rot, Eigen::Vector3d(p[0], p[1], p[2]));
    Eigen::Vector3d axis(a[0], a[1], a[2]);
    std::string jn = "joint" + std::to_string(i + 1);
    // As Pinocchio's URDF parser: a joint about a frame axis gets the specialised RX/RY/RZ.
    if (axis == Eigen::Vector3d::UnitX())
      parent = c.model.addJoint(parent, pinocchio::JointModelRX(), placement, jn);
    else if (axis == Eigen::Vector3d::UnitY())
      parent = c.model.addJoint(parent, pinocchio::JointModelRY(), placement, jn);
    else if (axis == Eigen::Vector3d::UnitZ())
      parent = c.model.addJoint(parent, pinocchio::JointModelRZ(), placement, jn);
    else
      parent = c.model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), placement, jn);
    Eigen::Matrix3d icom;
    icom << in3[0], in3[1], in3[2], in3[3], in3[4], in3[5], in3[6], in3[7], in3[8];
    c.model.appendBodyToJoint(
        parent, pinocchio::Inertia(m[0], Eigen::Vector3d(com[0], com[1], com[2]), icom),
        pinocchio::SE3::Identity());
  }
  for (int i = 0; i < c.n; ++i) c.model.armature[i] = take(lines, "armature", i)[0];
  for (auto key : {"q", "qd", "qdd", "tau", "tau_net", "ref_rnea", "ref_crba", "ref_coriolis",
                   "ref_aba"})
    c.rows[key] = take(lines, key, 0);
  return c;
}

static Eigen::VectorXd vec(const std::vector<double> &x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), x.size());
}

static Eigen::MatrixXd mat(const std::vector<double> &x, int n) {
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      x.data(), n, n);
}

static bool agree(const char *what, const Case &c, const Eigen::MatrixXd &got,
                  const Eigen::MatrixXd &want) {
  double err = (got - want).cwiseAbs().maxCoeff(), scale = std::max(1.0, want.cwiseAbs().maxCoeff());
  bool ok = err <= 1e-9 * scale;
  std::fprintf(stderr, "check %s %s: max |pinocchio - sfc-tune| = %.3e (scale %.3e) %s\n",
               c.name.c_str(), what, err, scale, ok ? "ok" : "DISAGREE");
  return ok;
}

template <typename F> static double time(int rounds, double ms, F f) {
  auto start = Clock::now();
  long calls = 0;
  while (std::chrono::duration<double>(Clock::now() - start).count() < 0.05) {
    f();
    ++calls;
  }
  double per = std::chrono::duration<double>(Clock::now() - start).count() / calls;
  long batch = std::max(1L, long(ms * 1e-3 / per));
  std::vector<double> ns;
  for (int r = 0; r < rounds; ++r) {
    auto t = Clock::now();
    for (long k = 0; k < batch; ++k) f();
    ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t).count() / batch);
  }
  std::sort(ns.begin(), ns.end());
  return ns[rounds / 2];
}

int main(int argc, char **argv) {
  int rounds = 31;
  double ms = 20.0;
  std::vector<Case> cases;
  for (int a = 1; a < argc; ++a) {
    std::string s = argv[a];
    if (s == "--rounds" && a + 1 < argc) rounds = std::atoi(argv[++a]);
    else if (s == "--ms" && a + 1 < argc) ms = std::atof(argv[++a]);
    else cases.push_back(load(argv[a]));
  }
  bool ok = true;
  for (auto &c : cases) {
    Data data(c.model);
    int n = c.n;
    Eigen::VectorXd q = vec(c.rows["q"]), qd = vec(c.rows["qd"]), qdd = vec(c.rows["qdd"]),
                    tau = vec(c.rows["tau_net"]);
    ok &= agree("rnea", c, pinocchio::rnea(c.model, data, q, qd, qdd), vec(c.rows["ref_rnea"]));
    Eigen::MatrixXd m = pinocchio::crba(c.model, data, q);
    m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
    ok &= agree("crba", c, m, mat(c.rows["ref_crba"], n));
    ok &= agree("coriolis", c, pinocchio::computeCoriolisMatrix(c.model, data, q, qd),
                mat(c.rows["ref_coriolis"], n));
    ok &= agree("aba", c, pinocchio::aba(c.model, data, q, qd, tau), vec(c.rows["ref_aba"]));
    auto report = [&](const char *k, double t) {
      std::printf("pinocchio %s %s %.1f\n", c.name.c_str(), k, t);
      std::fflush(stdout);
    };
    report("rnea", time(rounds, ms, [&] {
             clobber(q);
             keep(pinocchio::rnea(c.model, data, q, qd, qdd)(0));
           }));
    report("crba", time(rounds, ms, [&] {
             clobber(q);
             keep(pinocchio::crba(c.model, data, q)(0, 0));
           }));
    report("coriolis", time(rounds, ms, [&] {
             clobber(q);
             keep(pinocchio::computeCoriolisMatrix(c.model, data, q, qd)(0, 0));
           }));
    report("aba", time(rounds, ms, [&] {
             clobber(q);
             keep(pinocchio::aba(c.model, data, q, qd, tau)(0));
           }));
  }
  return ok ? 0 : 1;
}
