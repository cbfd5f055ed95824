/*
 * The inverse kinematics of an ortho-parallel arm with a spherical wrist, written from the
 * formulas of Brandstötter, Angerer and Hofbaur, "An Analytical Solution of the Inverse
 * Kinematics Problem of Industrial Serial Manipulators with an Ortho-parallel Basis and a
 * Spherical Wrist" (Austrian Robotics Workshop 2014), with libm: the anchor benchmarks/anchors.py
 * times ikgen's generated solvers against on the arms OPW takes.
 *
 * The arm is given by its seven OPW parameters (a1, a2, b, c1, c2, c3, c4) in the paper's own
 * frames and joint angles (no offsets, no sign corrections): at zero the arm stands upright,
 * R = Rz(θ1) Ry(θ2 + θ3) Rz(θ4) Ry(θ5) Rz(θ6). All eight solutions are computed; the ones whose
 * square roots or arc cosines are out of range are dropped (the paper returns NaN for them).
 * Angles as the formulas give them, not wrapped.
 */
#include <math.h>

#define PI 3.141592653589793

typedef struct {
    double a1, a2, b, c1, c2, c3, c4;
} opw_params;

int opw_ik(const opw_params *p, const double T[16], double q[][6]);

int opw_ik(const opw_params *p, const double T[16], double q[][6])
{
    const double r00 = T[0], r01 = T[1], r02 = T[2];
    const double r10 = T[4], r11 = T[5], r12 = T[6];
    const double r20 = T[8], r21 = T[9], r22 = T[10];
    /* the wrist centre */
    const double cx = T[3] - p->c4 * r02, cy = T[7] - p->c4 * r12, cz = T[11] - p->c4 * r22;
    const double nx1 = sqrt(cx * cx + cy * cy - p->b * p->b) - p->a1;
    const double tmp1 = atan2(cy, cx), tmp2 = atan2(p->b, nx1 + p->a1);
    const double th1[2] = {tmp1 - tmp2, tmp1 + tmp2 - PI};
    const double dz = cz - p->c1;
    const double s1_2 = nx1 * nx1 + dz * dz;
    const double tmp3 = nx1 + 2.0 * p->a1;
    const double s2_2 = tmp3 * tmp3 + dz * dz;
    const double kk = p->a2 * p->a2 + p->c3 * p->c3;
    const double s1 = sqrt(s1_2), s2 = sqrt(s2_2);
    const double c2_2 = p->c2 * p->c2;
    const double g1 = acos((s1_2 + c2_2 - kk) / (2.0 * s1 * p->c2));
    const double g2 = acos((s2_2 + c2_2 - kk) / (2.0 * s2 * p->c2));
    const double k = sqrt(kk);
    const double psi3 = atan2(p->a2, p->c3);
    const double e1 = acos((s1_2 - c2_2 - kk) / (2.0 * p->c2 * k));
    const double e2 = acos((s2_2 - c2_2 - kk) / (2.0 * p->c2 * k));
    const double f1 = atan2(nx1, dz), f2 = atan2(tmp3, dz);
    /* (θ1, θ2, θ3) of the four arm solutions: front elbow up/down, back elbow up/down */
    const double arm[4][3] = {{th1[0], -g1 + f1, e1 - psi3},
                              {th1[0], g1 + f1, -e1 - psi3},
                              {th1[1], -g2 - f2, e2 - psi3},
                              {th1[1], g2 - f2, -e2 - psi3}};
    int n = 0;
    for (int i = 0; i < 4; ++i) {
        const double t1 = arm[i][0], t2 = arm[i][1], t3 = arm[i][2];
        const double sn1 = sin(t1), cs1 = cos(t1), s23 = sin(t2 + t3), c23 = cos(t2 + t3);
        /* R0c^T R = Rz(θ4) Ry(θ5) Rz(θ6) */
        const double m = r02 * s23 * cs1 + r12 * s23 * sn1 + r22 * c23;
        const double t4 = atan2(r12 * cs1 - r02 * sn1, r02 * c23 * cs1 + r12 * c23 * sn1 - r22 * s23);
        const double t5 = atan2(sqrt(1.0 - m * m), m);
        const double t6 = atan2(r01 * s23 * cs1 + r11 * s23 * sn1 + r21 * c23,
                                -r00 * s23 * cs1 - r10 * s23 * sn1 - r20 * c23);
        const double wrist[2][3] = {{t4, t5, t6}, {t4 + PI, -t5, t6 - PI}};
        for (int j = 0; j < 2; ++j) {
            const double v[6] = {t1, t2, t3, wrist[j][0], wrist[j][1], wrist[j][2]};
            int ok = 1;
            for (int c = 0; c < 6; ++c) ok &= isfinite(v[c]) != 0;
            if (!ok) continue;
            for (int c = 0; c < 6; ++c) q[n][c] = v[c];
            ++n;
        }
    }
    return n;
}
