"""The paper's numbers: its published tables (paper Tables "MAE in simulation"
and "MAE in experiment") and the constants of its two scenarios, as the SSPs hold them."""

CASES = (1, 2, 3, 4, 5, 6)
CASE_LAW = {1: "LOS", 2: "ALOS, l = 0.005", 3: "ELOS, k = 10", 4: "ELOS, k = 2, kappa = 0.3",
            5: "IELOS, k = 10", 6: "IELOS, k = 2"}
PAPER_MAE = {1: (0.0310, 1.4261), 2: (0.0192, 0.9265), 3: (0.0143, 0.7753),
             4: (0.3809, 0.8365), 5: (0.0143, 0.7656), 6: (0.0139, 0.7682)}  # (x_e, y_e) [m]
CASE_KAPPA = {1: 10.0, 2: 10.0, 3: 10.0, 4: 0.3, 5: 10.0, 6: 10.0}          # 1/s (paper Table 4)
PAPER_POOL_MAE = {"LOS": (0.9439, 0.7395), "ALOS": (0.0392, 0.2641), "IELOS": (0.0309, 0.2001)}

# The circle scenario (paper section 4.2) and the pool (section 4.3), as the SSPs hold them.
CIRCLE_RADIUS_M = 10.0
CIRCLE_SPEED_M_S = 0.5
CIRCLE_DELTA_M = 2.0
CIRCLE_DURATION_S = 150.0
ALOS_GAIN_CIRCLE = 0.005          # l of case 2 [1/m^2]
POOL_SPEED_M_S = 0.3
POOL_DELTA_M = 10.0
POOL_ALOS_GAIN = 0.2
POOL_ESO_GAIN = 0.1
ILOS_SIGMA_M_S = 0.2              # the guidance default (fmus/guidance/README.md)
GUIDANCE_DT_INTERNAL_S = 0.005    # the guidance default: the x_e sampling offset depends on it
