// Peer benchmark: native (C++) Pinocchio on a URDF — RNEA, CRBA, ABA and the joint-torque
// regressor per call, on the same random states for every algorithm. Adapted from the shared
// peer ../shared/peers/pinocchio_native/rnea_bench.cpp (same timing method: mean over N calls,
// median/min/max over REPEATS), but the model comes from the URDF file that perceive benches.
// The model is the one Pinocchio's own URDF parser builds, dumped by dump_pinocchio_model.py
// (the pip wheel ships no urdfdom headers) and rebuilt here joint by joint with the same
// joint types (RX/RY/RZ specialisations). Algorithms are instantiated in this file, built with
// -O3 -march=native.
// usage: pinocchio_urdf_bench MODEL.txt [N=100000] [REPEATS=7]   (prints one JSON line)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include <fstream>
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
  {
    std::ifstream in(argv[1]);
    int njoints = 0;
    in >> njoints;
    if (!in || njoints <= 0) { std::fprintf(stderr, "cannot read model %s\n", argv[1]); return 2; }
    for (int i = 0; i < njoints; ++i) {
      std::string name, kind; int parent; double ax[3], R[9], p[3], mass, c[3], I[6];
      in >> name >> parent >> kind;
      for (double& v : ax) in >> v;
      for (double& v : R) in >> v;
      for (double& v : p) in >> v;
      in >> mass;
      for (double& v : c) in >> v;
      for (double& v : I) in >> v;
      Eigen::Matrix3d rot; rot << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
      pin::SE3 placement(rot, Eigen::Vector3d(p[0], p[1], p[2]));
      pin::JointIndex j;
      if (kind == "RX") j = model.addJoint(parent, pin::JointModelRX(), placement, name);
      else if (kind == "RY") j = model.addJoint(parent, pin::JointModelRY(), placement, name);
      else if (kind == "RZ") j = model.addJoint(parent, pin::JointModelRZ(), placement, name);
      else j = model.addJoint(parent, pin::JointModelRevoluteUnaligned(Eigen::Vector3d(ax[0], ax[1], ax[2])), placement, name);
      Eigen::Matrix3d inertia;
      inertia << I[0], I[1], I[3], I[1], I[2], I[4], I[3], I[4], I[5];
      model.appendBodyToJoint(j, pin::Inertia(mass, Eigen::Vector3d(c[0], c[1], c[2]), inertia));
    }
    for (int k = 0; k < model.nq; ++k) in >> model.lowerPositionLimit[k];
    for (int k = 0; k < model.nq; ++k) in >> model.upperPositionLimit[k];
    if (!in) { std::fprintf(stderr, "truncated model %s\n", argv[1]); return 2; }
  }
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.80665));
  pin::Data data(model);
  const int nv = model.nv;
  std::mt19937_64 rng(0);
  // 1,024 states cycled, as perceive's criterion bench does (cache-resident; the shared peer
  // draws n distinct states instead, which adds cache misses to every call).
  const int states = 1024;
  std::vector<Eigen::VectorXd> Q(states), V(states), A(states), T(states);
  for (int i = 0; i < states; ++i) {
    Q[i].resize(nv); V[i].resize(nv); A[i].resize(nv); T[i].resize(nv);
    for (int k = 0; k < nv; ++k) {
      std::uniform_real_distribution<double> uq(model.lowerPositionLimit[k], model.upperPositionLimit[k]);
      std::uniform_real_distribution<double> uv(-2, 2), ua(-5, 5), ut(-20, 20);
      Q[i][k] = uq(rng); V[i][k] = uv(rng); A[i][k] = ua(rng); T[i][k] = ut(rng);
    }
  }
  std::string r1 = bench("rnea_us", [&](int i) { i &= states - 1;
    return pin::rnea(model, data, Q[i], V[i], A[i])[0]; }, n, repeats);
  std::string r2 = bench("crba_us", [&](int i) { i &= states - 1;
    return pin::crba(model, data, Q[i])(0, 0); }, n, repeats);
  std::string r3 = bench("aba_us", [&](int i) { i &= states - 1;
    return pin::aba(model, data, Q[i], V[i], T[i], pin::Convention::LOCAL)[0]; }, n, repeats);
  std::string r3w = bench("aba_world_convention_us", [&](int i) { i &= states - 1;
    return pin::aba(model, data, Q[i], V[i], T[i], pin::Convention::WORLD)[0]; }, n, repeats);
  std::string r4 = bench("joint_torque_regressor_us", [&](int i) { i &= states - 1;
    return pin::computeJointTorqueRegressor(model, data, Q[i], V[i], A[i])(0, 0); }, n, repeats);
  std::printf("{\"bench\": \"pinocchio_urdf\", \"model\": \"%s\", \"unit\": \"us/call\", "
              "\"versions\": {\"pinocchio\": \"%s\"}, \"params\": {\"n_calls\": %d, \"repeats\": %d}, "
              "\"results\": {%s, %s, %s, %s, %s}}\n",
              argv[1], PINOCCHIO_VERSION, n, repeats, r1.c_str(), r2.c_str(), r3.c_str(), r3w.c_str(), r4.c_str());
  return 0;
}
