# Zero-error scenarios of the reference report (seed/geolocation_using_smartphone_sensors.txt),
# kept as data: the `zero_error_2d` / `zero_error_3d` rules read this file, nothing is in code.
# Units: metres and degrees.

two_d:
  source: "Section 4.2 (Figures 4-18, 4-19) and Appendix A (Figure A-1)"
  # Every scenario intersects at this target (Appendix A footnote).
  target_m: [200.0, 200.0]
  # The observers' positions are the inputs; each observer's angle is derived from its position
  # and the target as the report's method does (Section 4.2, Eq. 4-23/4-24). The angles printed
  # in Appendix A (4 decimals, counter-clockwise from +x) are kept to show the effect of their
  # rounding; `theta_*_printed_deg` are NOT used for the main result.
  angle_convention: "theta: degrees counter-clockwise from +x (Appendix A); heading = 90 - theta, clockwise from +y (Eq. 4-24)"
  reported_max_error_m: 1.404e-11   # Section 4.2 results: "from zero to 1.404e-11 meters"
  reported_zero_error_scenario: 2   # "only one scenario having exactly zero error"
  scenarios:
    - {id: 1, a_m: [-146.4102, 0], b_m: [-100, -100], theta_a_printed_deg: 30, theta_b_printed_deg: 45}
    - {id: 2, a_m: [100, 200], b_m: [200, 0], theta_a_printed_deg: 0, theta_b_printed_deg: 90}
    - {id: 3, a_m: [0, 200], b_m: [546.4102, 0], theta_a_printed_deg: 0, theta_b_printed_deg: 150}
    - {id: 4, a_m: [100, 373.2051], b_m: [100, 100], theta_a_printed_deg: -60, theta_b_printed_deg: 45}
    - id: 5
      a_m: [300, 373.2051]
      b_m: [300, 200]
      theta_a_printed_deg: -120
      theta_b_printed_deg: 0
      note: >-
        Appendix A prints theta_B = 0 deg for B at (300, 200): that line points away from the
        target (200, 200), which lies behind B. tan^-1(dy/dx) of Eq. 4-23 with dy = 0, dx = -100
        returns 0; the quadrant-correct angle (atan2) is 180 deg. Both lines still pass through
        the target, so the report's distance check could not reveal it.
    - {id: 6, a_m: [200, 500], b_m: [400, 546.4102], theta_a_printed_deg: -90, theta_b_printed_deg: -120}
    - {id: 7, a_m: [373.2051, 100], b_m: [300, 100], theta_a_printed_deg: 150, theta_b_printed_deg: 135}
    - {id: 8, a_m: [400, -100], b_m: [300, 0], theta_a_printed_deg: 123.6901, theta_b_printed_deg: 116.5651}
    - id: 9
      a_m: [150, -100]
      b_m: [250, -100]
      theta_a_printed_deg: 80.5376
      theta_b_printed_deg: 99.4624
      note: >-
        theta_A = atan(300 / 50) = 80.53768 deg is printed as 80.5376 (truncated, not rounded):
        the largest error with the printed angles.
    - {id: 10, a_m: [100, 500], b_m: [0, 300], theta_a_printed_deg: -71.5651, theta_b_printed_deg: -26.5651}

three_d:
  source: "Section 4.3 (Figures 4-20..4-23) and Appendix B"
  # Line of sight u = (cos(pitch) sin(yaw), cos(pitch) cos(yaw), sin(pitch)).
  angle_convention: "yaw: degrees clockwise from +y (+x = 90 deg, -x = -90 deg); pitch: degrees above the x-y plane"
  # `matlab_printed` is the least-squares point the report prints for the scenario, as printed
  # (strings keep the printed decimals: the check is equality to that many decimals).
  groups:
    - {id: fig4-20, title: "Figure 4-20: scenarios 1-4", scenarios: [1, 2, 3, 4]}
    - {id: fig4-21, title: "Figure 4-21: scenarios 5-8", scenarios: [5, 6, 7, 8]}
    - {id: fig4-22, title: "Figure 4-22: scenarios 9-12", scenarios: [9, 10, 11, 12]}
    - {id: fig4-23, title: "Figure 4-23: scenarios 13-16", scenarios: [13, 14, 15, 16]}
  scenarios:
    - {id: 1, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 0, b_m: [100, 0, 0], yaw_b_deg: -45, pitch_b_deg: 0, matlab_printed: ["50", "50", "0"], printed_in: "Section 4.3"}
    - {id: 2, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 20, b_m: [100, 0, 0], yaw_b_deg: -45, pitch_b_deg: 20, matlab_printed: ["50", "50", "25.7366"], printed_in: "Section 4.3"}
    - {id: 3, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 20, b_m: [100, 0, 0], yaw_b_deg: -45, pitch_b_deg: 0, matlab_printed: ["47.076", "47.076", "11.363"], printed_in: "Section 4.3"}
    - {id: 4, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 0, b_m: [100, 0, 0], yaw_b_deg: -45, pitch_b_deg: 20, matlab_printed: ["52.9244", "47.0756", "11.3630"], printed_in: "Section 4.3"}
    - {id: 5, a_m: [10, 10, 10], yaw_a_deg: 30, pitch_a_deg: 0, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 0, matlab_printed: ["100.0000", "165.8846", "10.0000"], printed_in: "Appendix B"}
    - {id: 6, a_m: [10, 10, 10], yaw_a_deg: 30, pitch_a_deg: 20, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 20, matlab_printed: ["99.6252", "165.9850", "71.1260"], printed_in: "Appendix B"}
    - {id: 7, a_m: [10, 10, 10], yaw_a_deg: 30, pitch_a_deg: 20, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 0, matlab_printed: ["84.4137", "111.8922", "31.4115"], printed_in: "Appendix B"}
    - {id: 8, a_m: [10, 10, 10], yaw_a_deg: 30, pitch_a_deg: 0, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 20, matlab_printed: ["88.3103", "118.6412", "28.5429"], printed_in: "Appendix B"}
    - {id: 9, a_m: [10, 10, 10], yaw_a_deg: 60, pitch_a_deg: 0, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 0, matlab_printed: ["100.0000", "61.9615", "10.0000"], printed_in: "Appendix B"}
    - {id: 10, a_m: [10, 10, 10], yaw_a_deg: 60, pitch_a_deg: 20, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 20, matlab_printed: ["98.3112", "62.9366", "38.3687"], printed_in: "Appendix B"}
    - {id: 11, a_m: [10, 10, 10], yaw_a_deg: 60, pitch_a_deg: 20, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 0, matlab_printed: ["93.2447", "54.1612", "26.0734"], printed_in: "Appendix B"}
    - {id: 12, a_m: [10, 10, 10], yaw_a_deg: 60, pitch_a_deg: 0, b_m: [100, 10, 10], yaw_b_deg: 0, pitch_b_deg: 20, matlab_printed: ["98.3112", "57.0863", "18.0367"], printed_in: "Appendix B"}
    - {id: 13, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 0, b_m: [100, 0, 20], yaw_b_deg: -45, pitch_b_deg: 0, matlab_printed: ["50", "50", "10"], printed_in: "Section 4.3"}
    - {id: 14, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 20, b_m: [100, 0, 20], yaw_b_deg: -45, pitch_b_deg: 20, matlab_printed: ["54.0692", "50", "35.7366"], printed_in: "Section 4.3"}
    - {id: 15, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 20, b_m: [100, 0, 20], yaw_b_deg: -45, pitch_b_deg: 0, matlab_printed: ["49.3482", "49.3482", "22.5328"], printed_in: "Appendix B"}
    - {id: 16, a_m: [0, 0, 0], yaw_a_deg: 45, pitch_a_deg: 0, b_m: [100, 0, 20], yaw_b_deg: -45, pitch_b_deg: 20, matlab_printed: ["55.1970", "44.8030", "20.1932"], printed_in: "Appendix B"}
