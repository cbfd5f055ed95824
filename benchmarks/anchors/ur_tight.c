/*
 * A tight hand-written inverse kinematics of the UR5 (Universal Robots' published DH table), for
 * benchmarks/anchors.py: what a careful engineer writes by hand for this one arm, to time
 * ikgen's generated solver against. Every solution (up to 8) in [-pi, pi]; 0 out of reach.
 *
 *   θ1 from the wrist point's distance d4 to the plane of axes 2-4 (two roots);
 *   θ5 from the tool axis along axis 2 (±); θ6 and θ2 + θ3 + θ4 from axis 2 in the tool frame
 *   and from axis 5 = (z1 × z6) / sin θ5; θ2, θ3 by the law of cosines in the plane of axes 2-4,
 *   the second root's angles taken from the first's (-θ3, and the correction to θ2 mirrored).
 *
 * 20 atan2, 7 square roots, 3 divisions. ATAN2 is libm's atan2 unless the build defines it
 * (the benchmark builds one copy with libm's, one with ikgen's branch-free atan2); NAME is the
 * function's name.
 */
#include <math.h>

#ifndef ATAN2
#define ATAN2 atan2
#endif
#ifndef NAME
#define NAME ur_tight_ik
#endif

#define D1 0.089159
#define A2 (-0.425)
#define A3 (-0.39225)
#define D4 0.10915
#define D5 0.09465
#define D6 0.0823
#define PI 3.141592653589793

static double wrap(double x) { return x > PI ? x - 2.0 * PI : (x < -PI ? x + 2.0 * PI : x); }

int NAME(const double T[16], double q[][6]);

int NAME(const double T[16], double q[][6])
{
    const double r00 = T[0], r02 = T[2], px = T[3];
    const double r10 = T[4], r11 = T[5], r01 = T[1], r12 = T[6], py = T[7];
    const double r22 = T[10], pz = T[11];
    const double wx = px - D6 * r02, wy = py - D6 * r12, wz = pz - D6 * r22 - D1;
    const double rr = wx * wx + wy * wy;
    if (!(rr >= D4 * D4)) return 0;
    const double h = sqrt(rr - D4 * D4), irr = 1.0 / rr;
    int n = 0;
    for (int i = 0; i < 2; ++i) {
        /* θ1 = atan2(wy, wx) + asin(d4 / r), or its mirror through the base axis */
        const double c1 = i ? -(wx * h + wy * D4) * irr : (wx * h - wy * D4) * irr;
        const double s1 = i ? (wx * D4 - wy * h) * irr : (wy * h + wx * D4) * irr;
        const double t1 = ATAN2(s1, c1);
        const double c5 = (px * s1 - py * c1 - D4) * (1.0 / D6);
        if (!(fabs(c5) <= 1.0)) continue;
        const double s5 = sqrt(1.0 - c5 * c5);
        const double t5 = ATAN2(s5, c5);
        const double t6 = ATAN2(r11 * c1 - r01 * s1, r00 * s1 - r10 * c1);
        /* axis 5 in the frame of axis 2 (x1 = (c1, s1, 0), y1 = z0), times sin θ5 */
        const double vx = -r22, vy = s1 * r12 + c1 * r02;
        const double t234 = ATAN2(vx, -vy);
        const double is5 = D5 / s5;
        for (int j = 0; j < 2; ++j) {
            /* -θ5 turns axis 5 and θ6, θ2 + θ3 + θ4 by half a turn */
            const double sg = j ? -1.0 : 1.0;
            const double qx = wx * c1 + wy * s1 - sg * vx * is5, qy = wz - sg * vy * is5;
            const double c3 = (qx * qx + qy * qy - A2 * A2 - A3 * A3) * (1.0 / (2.0 * A2 * A3));
            if (!(fabs(c3) <= 1.0)) continue;
            const double s3 = sqrt(1.0 - c3 * c3);
            const double t3 = ATAN2(s3, c3);
            const double base = ATAN2(qy, qx), bend = ATAN2(A3 * s3, A2 + A3 * c3);
            const double a5 = sg * t5, a6 = j ? wrap(t6 + PI) : t6, a234 = j ? wrap(t234 + PI) : t234;
            for (int k = 0; k < 2; ++k) {
                const double a3 = k ? -t3 : t3, a2 = wrap(k ? base + bend : base - bend);
                q[n][0] = t1;
                q[n][1] = a2;
                q[n][2] = a3;
                q[n][3] = wrap(wrap(a234 - a2 - a3));
                q[n][4] = a5;
                q[n][5] = a6;
                ++n;
            }
        }
    }
    return n;
}
