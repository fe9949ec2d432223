// Peer benchmark: native (C++) Pinocchio on a URDF — RNEA, CRBA, ABA and the joint-torque
// regressor per call, on the same random states for every algorithm. Adapted from the shared
// peer ../shared/peers/pinocchio_native/rnea_bench.cpp (same timing method: mean over N calls,
// median/min/max over REPEATS), but the model comes from the URDF file that perceive benches.
// Algorithms are instantiated in this file, built with -O3 -march=native.
// usage: pinocchio_urdf_bench FILE.urdf [N=100000] [REPEATS=7]   (prints one JSON line)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "pinocchio/parsers/urdf.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/regressor.hpp"
#include "pinocchio/algorithm/rnea.hpp"

namespace pin = pinocchio;

static double cpu_now() {
  timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec;
}
static double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end()); size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
static std::string bench(const char* name, F f, int n, int repeats) {
  volatile double sink = 0;
  for (int i = 0; i < std::min(n, 2000); ++i) sink = sink + f(i);
  std::vector<double> w, c;
  for (int r = 0; r < repeats; ++r) {
    double t0 = wall_now(), c0 = cpu_now();
    for (int i = 0; i < n; ++i) sink = sink + f(i);
    double t1 = wall_now(), c1 = cpu_now();
    w.push_back((t1 - t0) / n * 1e6); c.push_back((c1 - c0) / n * 1e6);
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "\"%s\": {\"median\": %.5g, \"min\": %.5g, \"max\": %.5g, \"cpu_median\": %.5g}",
                name, median(w), *std::min_element(w.begin(), w.end()),
                *std::max_element(w.begin(), w.end()), median(c));
  return buf;
}

int main(int argc, char** argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: %s FILE.urdf [N] [REPEATS]\n", argv[0]); return 2; }
  int n = argc > 2 ? std::atoi(argv[2]) : 100000;
  int repeats = argc > 3 ? std::atoi(argv[3]) : 7;
  pin::Model model;
  pin::urdf::buildModel(argv[1], model);
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.80665));
  pin::Data data(model);
  const int nv = model.nv;
  std::mt19937_64 rng(0);
  std::vector<Eigen::VectorXd> Q(n), V(n), A(n), T(n);
  for (int i = 0; i < n; ++i) {
    Q[i].resize(nv); V[i].resize(nv); A[i].resize(nv); T[i].resize(nv);
    for (int k = 0; k < nv; ++k) {
      std::uniform_real_distribution<double> uq(model.lowerPositionLimit[k], model.upperPositionLimit[k]);
      std::uniform_real_distribution<double> uv(-2, 2), ua(-5, 5), ut(-20, 20);
      Q[i][k] = uq(rng); V[i][k] = uv(rng); A[i][k] = ua(rng); T[i][k] = ut(rng);
    }
  }
  std::string r1 = bench("rnea_us", [&](int i) { return pin::rnea(model, data, Q[i], V[i], A[i])[0]; }, n, repeats);
  std::string r2 = bench("crba_us", [&](int i) { return pin::crba(model, data, Q[i])(0, 0); }, n, repeats);
  std::string r3 = bench("aba_us", [&](int i) {
    return pin::aba(model, data, Q[i], V[i], T[i], pin::Convention::LOCAL)[0]; }, n, repeats);
  std::string r4 = bench("joint_torque_regressor_us", [&](int i) {
    return pin::computeJointTorqueRegressor(model, data, Q[i], V[i], A[i])(0, 0); }, n, repeats);
  std::printf("{\"bench\": \"pinocchio_urdf\", \"urdf\": \"%s\", \"unit\": \"us/call\", "
              "\"versions\": {\"pinocchio\": \"%s\"}, \"params\": {\"n_calls\": %d, \"repeats\": %d}, "
              "\"results\": {%s, %s, %s, %s}}\n",
              argv[1], PINOCCHIO_VERSION, n, repeats, r1.c_str(), r2.c_str(), r3.c_str(), r4.c_str());
  return 0;
}
