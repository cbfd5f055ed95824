/*
 * C++ timing loop for benchmarks/anchors.py: ikgen's generated C solvers against hand-written
 * and generated anchors, called from one loop on the same poses, interleaved.
 *
 *   groups and their solvers (the pose set each reads, in its own frames):
 *     ur5     ikgen_ur5 (0), ikgen_ur5_batch (0), ur_kin (1), ur_tight_ikgen_atan2 (0), ur_tight_libm (0)
 *     kr6     ikgen_kr6 (0), ikgen_kr6_batch (0), opw_kr6 (0), ikfast_kr6 (0)
 *     irb140  ikgen_irb140 (0), ikgen_irb140_batch (0), opw_irb140 (0)
 *     puma    ikgen_puma (0), ikgen_puma_batch (0), opw_puma (0)
 *     ur10e   ikgen_ur10e (0), ikgen_ur10e_batch (0)
 *     kingkong ikgen_kingkong (0), ikgen_kingkong_batch (0)
 *
 *   a _batch solver is ikgen's _ik_batch, called once per block (its time divided by the block's
 *   poses); the others are called pose by pose
 *
 *   ./anchors time GROUP N PASSES BLOCK out.bin poses0.bin [poses1.bin]
 *   ./anchors only SOLVER N poses.bin      (each pose solved once: for cachegrind; SOLVER none
 *                                           runs the loop alone)
 *
 * Each pose file holds N row-major 4x4 poses. A time run walks the poses PASSES times in blocks
 * of BLOCK; each block is solved by every solver of the group in turn (the order rotating from
 * block to block), timed with one clock pair per solver and block. out.bin gets, per solver, the
 * PASSES * ceil(N / BLOCK) mean ns per call of its blocks, then per solver the N solution counts,
 * then per solver N * 16 * 6 joint values (its solutions of each pose, unused rows 0), for the
 * script's comparisons and FK check.
 */
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#define IKFAST_HAS_LIBRARY /* the declarations of ComputeIk and ComputeFk */
#include "ikfast.h"

#define MAXS 16
#define BATCH_MAX 8 /* the solution rows per pose of ikgen's _ik_batch: every arm here has at most 8 */

/* ur_kin.h's declaration (the header itself defines macros named a2, d1, ... that would clash) */
namespace ur_kinematics {
int inverse(const double *T, double *q_sols, double q6_des);
}

extern "C" {
void ur5_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
void kr6_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
void irb140_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
void puma_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
void ur10e_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
void kingkong_ik_batch(size_t n, const double *poses, double (*solutions)[6], int *counts);
int ur10e_ik(const double pose[16], double solutions[][6]);
int kingkong_ik(const double pose[16], double solutions[][6]);
int ur5_ik(const double pose[16], double solutions[][6]);
int kr6_ik(const double pose[16], double solutions[][6]);
int irb140_ik(const double pose[16], double solutions[][6]);
int puma_ik(const double pose[16], double solutions[][6]);
int ur_tight_ikgen_atan2(const double T[16], double q[][6]);
int ur_tight_libm(const double T[16], double q[][6]);
typedef struct {
    double a1, a2, b, c1, c2, c3, c4;
} opw_params;
int opw_ik(const opw_params *p, const double T[16], double q[][6]);
}

static const opw_params KR6 = {0.025, -0.035, 0.0, 0.400, 0.455, 0.420, 0.080};
static const opw_params IRB140 = {0.070, 0.0, 0.0, 0.352, 0.360, 0.380, 0.065};
static const opw_params PUMA = {0.0, -0.0203, 0.15005, 0.67183, 0.4318, 0.4318, 0.0};

typedef int (*solve_fn)(const double *pose, double (*sols)[6]);
typedef void (*batch_fn)(size_t n, const double *poses, double (*sols)[6], int *counts);

static int ikgen_ur5(const double *p, double (*s)[6]) { return ur5_ik(p, s); }
static int ikgen_kr6(const double *p, double (*s)[6]) { return kr6_ik(p, s); }
static int ikgen_irb140(const double *p, double (*s)[6]) { return irb140_ik(p, s); }
static int ikgen_puma(const double *p, double (*s)[6]) { return puma_ik(p, s); }
static int ikgen_ur10e(const double *p, double (*s)[6]) { return ur10e_ik(p, s); }
static int ikgen_kingkong(const double *p, double (*s)[6]) { return kingkong_ik(p, s); }
static int tight_ikgen(const double *p, double (*s)[6]) { return ur_tight_ikgen_atan2(p, s); }
static int tight_libm(const double *p, double (*s)[6]) { return ur_tight_libm(p, s); }
static int opw_kr6(const double *p, double (*s)[6]) { return opw_ik(&KR6, p, s); }
static int opw_irb140(const double *p, double (*s)[6]) { return opw_ik(&IRB140, p, s); }
static int opw_puma(const double *p, double (*s)[6]) { return opw_ik(&PUMA, p, s); }
static int ur_kin(const double *p, double (*s)[6]) { return ur_kinematics::inverse(p, &s[0][0], 0.0); }

static int ikfast_kr6(const double *p, double (*s)[6])
{
    const double t[3] = {p[3], p[7], p[11]};
    const double r[9] = {p[0], p[1], p[2], p[4], p[5], p[6], p[8], p[9], p[10]};
    ikfast::IkSolutionList<double> list;
    if (!ComputeIk(t, r, NULL, list)) return 0;
    const int n = (int)list.GetNumSolutions() < MAXS ? (int)list.GetNumSolutions() : MAXS;
    std::vector<double> v(6);
    for (int i = 0; i < n; ++i) {
        list.GetSolution(i).GetSolution(&v[0], NULL);
        for (int k = 0; k < 6; ++k) s[i][k] = v[k];
    }
    return n;
}

/* a solver called pose by pose (fn), or on a whole block of poses at once (batch: ikgen's _ik_batch) */
struct Solver {
    const char *group, *name;
    solve_fn fn;
    int set;
    batch_fn batch;
};

static const Solver SOLVERS[] = {
    {"ur5", "ikgen_ur5", ikgen_ur5, 0, NULL},
    {"ur5", "ikgen_ur5_batch", NULL, 0, ur5_ik_batch},
    {"ur5", "ur_kin", ur_kin, 1, NULL},
    {"ur5", "ur_tight_ikgen_atan2", tight_ikgen, 0, NULL},
    {"ur5", "ur_tight_libm", tight_libm, 0, NULL},
    {"kr6", "ikgen_kr6", ikgen_kr6, 0, NULL},
    {"kr6", "ikgen_kr6_batch", NULL, 0, kr6_ik_batch},
    {"kr6", "opw_kr6", opw_kr6, 0, NULL},
    {"kr6", "ikfast_kr6", ikfast_kr6, 0, NULL},
    {"irb140", "ikgen_irb140", ikgen_irb140, 0, NULL},
    {"irb140", "ikgen_irb140_batch", NULL, 0, irb140_ik_batch},
    {"irb140", "opw_irb140", opw_irb140, 0, NULL},
    {"puma", "ikgen_puma", ikgen_puma, 0, NULL},
    {"puma", "ikgen_puma_batch", NULL, 0, puma_ik_batch},
    {"puma", "opw_puma", opw_puma, 0, NULL},
    {"ur10e", "ikgen_ur10e", ikgen_ur10e, 0, NULL},
    {"ur10e", "ikgen_ur10e_batch", NULL, 0, ur10e_ik_batch},
    {"kingkong", "ikgen_kingkong", ikgen_kingkong, 0, NULL},
    {"kingkong", "ikgen_kingkong_batch", NULL, 0, kingkong_ik_batch},
};
static const int NSOLVERS = sizeof SOLVERS / sizeof SOLVERS[0];

static double sols[MAXS][6];
static volatile double sink_;

/* solutions of poses[0..n) by s into out (n * MAXS rows, unused ones left as they are), counts into k */
static void solve_all(const Solver *s, const double *poses, long n, double (*out)[6], int *k)
{
    if (s->batch) {
        static std::vector<double> buf;
        buf.assign(n * MAXS * 6, 0.0);
        s->batch((size_t)n, poses, (double (*)[6])buf.data(), k);
        for (long i = 0; i < n; ++i)
            for (int j = 0; j < 6 * (k[i] > 0 ? k[i] : 0); ++j) (&out[i * MAXS][0])[j] = buf[i * BATCH_MAX * 6 + j];
        return;
    }
    for (long i = 0; i < n; ++i) {
        k[i] = s->fn(poses + 16 * i, sols);
        for (int j = 0; j < 6 * k[i]; ++j) (&out[i * MAXS][0])[j] = (&sols[0][0])[j];
    }
}

static double now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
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

static int usage(const char *argv0)
{
    std::fprintf(stderr, "usage: %s time GROUP N PASSES BLOCK out.bin poses0.bin [poses1.bin]\n"
                         "       %s only SOLVER N poses.bin\n", argv0, argv0);
    return 2;
}

int main(int argc, char **argv)
{
    if (argc == 5 && std::strcmp(argv[1], "only") == 0) {
        const long n = std::atol(argv[3]);
        const std::vector<double> poses = read(argv[4], n);
        const Solver *s = NULL;
        for (int i = 0; i < NSOLVERS; ++i)
            if (std::strcmp(SOLVERS[i].name, argv[2]) == 0) s = &SOLVERS[i];
        if (s == NULL && std::strcmp(argv[2], "none") != 0) return usage(argv[0]);
        double total = 0;
        if (s && s->batch) {
            std::vector<double> out(n * MAXS * 6);
            std::vector<int> k(n);
            s->batch((size_t)n, poses.data(), (double (*)[6])out.data(), k.data());
            total = out[0];
        } else {
            for (long i = 0; i < n; ++i) total += s ? s->fn(&poses[16 * i], sols) + sols[0][0] : poses[16 * i];
        }
        sink_ = total;
        return 0;
    }
    if (argc < 8 || std::strcmp(argv[1], "time") != 0) return usage(argv[0]);
    std::vector<const Solver *> group;
    for (int i = 0; i < NSOLVERS; ++i)
        if (std::strcmp(SOLVERS[i].group, argv[2]) == 0) group.push_back(&SOLVERS[i]);
    if (group.empty()) return usage(argv[0]);
    const long n = std::atol(argv[3]), passes = std::atol(argv[4]), block = std::atol(argv[5]);
    std::vector<std::vector<double> > sets;
    for (int a = 7; a < argc; ++a) sets.push_back(read(argv[a], n));
    const int m = (int)group.size();
    for (int s = 0; s < m; ++s)
        if (group[s]->set >= (int)sets.size()) return usage(argv[0]);
    const long nb = (n + block - 1) / block;
    std::vector<double> times(m * passes * nb), counts(m * n), all(m * n * MAXS * 6, 0.0);
    std::vector<double> bsol(block * MAXS * 6);
    std::vector<int> bcount(block);
    for (long pass = 0; pass < passes; ++pass) {
        for (long b = 0; b < nb; ++b) {
            const long lo = b * block, hi = lo + block < n ? lo + block : n;
            for (int turn = 0; turn < m; ++turn) {
                const int s = (int)((b + pass + turn) % m);
                const double *src = sets[group[s]->set].data();
                const solve_fn fn = group[s]->fn;
                const double t0 = now_ns();
                if (group[s]->batch) {
                    group[s]->batch((size_t)(hi - lo), src + 16 * lo, (double (*)[6])bsol.data(), bcount.data());
                    sink_ = bsol[0];
                } else {
                    for (long i = lo; i < hi; ++i) {
                        fn(src + 16 * i, sols);
                        sink_ = sols[0][0];
                    }
                }
                times[(s * passes + pass) * nb + b] = (now_ns() - t0) / (double)(hi - lo);
            }
        }
    }
    std::vector<int> k(n);
    for (int s = 0; s < m; ++s) {
        solve_all(group[s], sets[group[s]->set].data(), n, (double (*)[6])&all[s * n * MAXS * 6], k.data());
        for (long i = 0; i < n; ++i) counts[s * n + i] = k[i];
    }
    FILE *f = std::fopen(argv[6], "wb");
    std::fwrite(times.data(), sizeof(double), times.size(), f);
    std::fwrite(counts.data(), sizeof(double), counts.size(), f);
    std::fwrite(all.data(), sizeof(double), all.size(), f);
    std::fclose(f);
    return 0;
}
