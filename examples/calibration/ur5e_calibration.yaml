# A UR5e's kinematics calibration in the form the ROS driver's calibration tool writes
# (ur_calibration: my_robot_calibration.yaml), for the tests and the docs (docs/real-arms.md).
# Made from the built-in ur5e table with the deltas below in the pattern real UR calibrations
# have: on the parallel joints 2, 3, 4 large d that cancel (their sum is 0), angle deltas of a
# few 1e-4 rad:
#   delta_theta = [1.1e-4, 4.8e-4, -8.7e-4, 3.9e-4, -2.2e-4, 3.1e-4]
#   delta_d     = [1.3e-4, 0.2137412, -0.3308861, 0.1171449, 2.4e-4, -1.6e-4]
#   delta_a     = [-9e-5, 2.7e-4, -3.1e-4, 1.2e-4, 5e-5, 0]
#   delta_alpha = [2.1e-4, -7.4e-4, 4.3e-4, 1.6e-4, -3.2e-4, 0]
# Segment k is Transx(a_{k-1}) Rotx(alpha_{k-1}) Transz(d_k) Rotz(theta_k) of the calibrated
# table (a_0 = alpha_0 = 0), as x y z and roll pitch yaw (R = Rz(yaw) Ry(pitch) Rx(roll)).
kinematics:
  shoulder:
    x: 0.0
    y: 0.0
    z: 0.16263
    roll: 0.0
    pitch: -0.0
    yaw: 0.00011
  upper_arm:
    x: -9e-05
    y: -0.21374119528700655
    z: -4.488565167008666e-05
    roll: 1.5710063268190886
    pitch: -0.0004799999894159992
    yaw: -1.0080000700055179e-07
  forearm:
    x: -0.42473
    y: -0.0002448556916528358
    z: -0.33088600940338997
    roll: -0.0007399997199471199
    pitch: -6.437998600272066e-07
    yaw: -0.0008699997617941311
  wrist_1:
    x: -0.39250999999999997
    y: -0.00010769130368131291
    z: 0.25044487684636935
    roll: 0.0004299999672985044
    pitch: -1.67699990580851e-07
    yaw: 0.0003899999639445042
  wrist_2:
    x: 0.00012
    y: -0.099939998720768
    z: -1.5990399931761974e-05
    roll: 1.5709563267987685
    pitch: 0.000219999997184
    yaw: 3.520000041767954e-08
  wrist_3:
    x: 5e-05
    y: 0.09943999490867204
    z: -3.1820799456928673e-05
    roll: -1.5711163268102726
    pitch: 0.00030999998412799967
    yaw: -9.920000148470448e-08
  hash: calib_example_ur5e
