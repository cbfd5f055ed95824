/*
 * C++ timing loop for benchmarks/anchors.py: ikgen's generated C solver for the UR5 and Kelsey
 * Hawkins' hand-written UR solver (ur_kin.cpp, as ROS-Industrial's universal_robot ships it),
 * called from one loop on the same poses, interleaved.
 *
 *   cc -O2 -std=c99 -c ur5_ik.c
 *   c++ -O2 -I<ur_kinematics> -c anchor_driver.cpp ur_kin.cpp
 *   c++ -O2 anchor_driver.o ur_kin.o ur5_ik.o -o anchors
 *   ./anchors poses.bin poses_ur.bin N PASSES BLOCK out.bin
 *
 * poses.bin holds N row-major 4x4 poses in ikgen's frames, poses_ur.bin the same poses in
 * ur_kin's (base_link and ee_link: B·T·E). Every pass walks the poses in blocks of BLOCK; each
 * block is solved by both solvers in turn (the order alternating from block to block), timed
 * with one clock pair per solver and block. out.bin gets, per solver, the PASSES * ceil(N /
 * BLOCK) mean ns per call of its blocks, then per solver the N solution counts, then two numbers:
 * the poses where some ur_kin solution is none of ikgen's, and where some ikgen solution is
 * none of ur_kin's (every joint within 1e-6 rad, wrapped), then per solver N * 8 * 6 joint
 * values, its solutions of each pose (unused rows 0), for the script's FK check.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <vector>

#include "ur_kin.h"

extern "C" int ur5_ik(const double pose[16], double solutions[][6]);

static double now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static double sols_ik[8][6], sols_ur[8 * 6];
static volatile double sink_;

static int solve(int s, const double *p)
{
    if (s == 0) {
        const int n = ur5_ik(p, sols_ik);
        sink_ = sols_ik[0][0];
        return n;
    }
    const int n = ur_kinematics::inverse(p, sols_ur, 0.0);
    sink_ = sols_ur[0];
    return n;
}

static double wrap(double x)
{
    x = std::fmod(x + M_PI, 2.0 * M_PI);
    if (x < 0) x += 2.0 * M_PI;
    return x - M_PI;
}

/* every row of a (na x 6) is within 1e-6 rad of some row of b (nb x 6) */
static bool within(const double *a, int na, const double *b, int nb)
{
    for (int i = 0; i < na; ++i) {
        bool found = false;
        for (int j = 0; j < nb && !found; ++j) {
            bool same = true;
            for (int k = 0; k < 6 && same; ++k) same = std::fabs(wrap(a[6 * i + k] - b[6 * j + k])) < 1e-6;
            found = same;
        }
        if (!found) return false;
    }
    return true;
}

static std::vector<double> read(const char *path, long n)
{
    std::vector<double> v(16 * n);
    FILE *f = std::fopen(path, "rb");
    if (!f || std::fread(v.data(), sizeof(double), v.size(), f) != v.size()) {
        std::fprintf(stderr, "cannot read %ld poses from %s\n", n, path);
        std::exit(1);
    }
    std::fclose(f);
    return v;
}

int main(int argc, char **argv)
{
    if (argc != 7) {
        std::fprintf(stderr, "usage: %s poses.bin poses_ur.bin N PASSES BLOCK out.bin\n", argv[0]);
        return 2;
    }
    const long n = std::atol(argv[3]), passes = std::atol(argv[4]), block = std::atol(argv[5]);
    const std::vector<double> ik = read(argv[1], n), ur = read(argv[2], n);
    const long nb = (n + block - 1) / block;
    std::vector<double> times(2 * passes * nb), counts(2 * n);
    const double *src[2] = {ik.data(), ur.data()};
    for (long pass = 0; pass < passes; ++pass) {
        for (long b = 0; b < nb; ++b) {
            const long lo = b * block, hi = lo + block < n ? lo + block : n;
            for (int turn = 0; turn < 2; ++turn) {
                const int s = (int)((b + pass + turn) % 2);
                const double t0 = now_ns();
                for (long i = lo; i < hi; ++i) {
                    const int m = solve(s, src[s] + 16 * i);
                    if (pass == 0) counts[s * n + i] = m;
                }
                times[(s * passes + pass) * nb + b] = (now_ns() - t0) / (double)(hi - lo);
            }
        }
    }
    double only_ur = 0, only_ik = 0;
    std::vector<double> all(2 * n * 8 * 6, 0.0);
    for (long i = 0; i < n; ++i) {
        const int a = ur5_ik(ik.data() + 16 * i, sols_ik);
        const int c = ur_kinematics::inverse(ur.data() + 16 * i, sols_ur, 0.0);
        if (!within(sols_ur, c, &sols_ik[0][0], a)) only_ur += 1;
        if (!within(&sols_ik[0][0], a, sols_ur, c)) only_ik += 1;
        for (int j = 0; j < 6 * a; ++j) all[i * 48 + j] = (&sols_ik[0][0])[j];
        for (int j = 0; j < 6 * c; ++j) all[(n + i) * 48 + j] = sols_ur[j];
    }
    FILE *f = std::fopen(argv[6], "wb");
    std::fwrite(times.data(), sizeof(double), times.size(), f);
    std::fwrite(counts.data(), sizeof(double), counts.size(), f);
    std::fwrite(&only_ur, sizeof(double), 1, f);
    std::fwrite(&only_ik, sizeof(double), 1, f);
    std::fwrite(all.data(), sizeof(double), all.size(), f);
    std::fclose(f);
    return 0;
}
