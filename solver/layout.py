"""Index constants of the plain arrays shared by the kernels, the state record and checkpoints.

Numba treats module-level integers as compile-time constants, so naming slots costs nothing.
"""

# --- physical and numerical parameters: `params` (float64 vector) ---------------------------
P_D = 0            # disk diameter d [m]
P_MASS = 1         # disk mass m [kg]
P_K1 = 2           # loading stiffness K1 [N/m]
P_K2 = 3           # unloading stiffness K2 [N/m]
P_L = 4            # cell period L = W d [m]
P_W = 5            # wall disks per row W (stored as float)
P_U = 6            # imposed horizontal speed of the top block u [m/s]
P_MTOP = 7         # top block mass m_top [kg]
P_G = 8            # gravity on the top block g [m/s^2]
P_G_DISKS = 9      # gravity on free disks [m/s^2] (0 = thesis)
P_DT = 10          # time step dt [s]
P_LAW = 11         # contact law: LAW_* below
P_INTEGRATOR = 12  # integrator: INT_* below
P_FREE_FLIGHT = 13  # 1 = jump across contact-free stretches
P_OVERLAP_MAX = 14  # largest overlap treated as valid [m]
P_Y_CEILING = 15   # top-block height above which the block has flown off [m]
P_PROFILE_DT = 16  # simulated time between profile samples [s]
P_BIN_H = 17       # profile bin height [m]
P_SKIN = 18        # neighbour-list skin [m]; also bounds free-flight jumps
P_VERLET_LIST = 19  # 1 = cell-built Verlet list, 0 = static all-pairs list
P_X_FLOOR = 20     # x offset of the floor row [m] (0 in the thesis scene)
P_PARTS = 21       # disk index ranges evaluated separately (threads share them; see forces)
N_PARAMS = 22

LAW_WALTON_BRAUN = 0
LAW_SNOFLO1988 = 1
INT_VERLET = 0
INT_SNOFLO1988 = 1

# --- top block: `top` (float64 vector) ---------------------------------------------------------
T_X = 0    # horizontal shift of the top row, wrapped into [0, L) [m]
T_Y = 1    # height of the top row's centres [m]
T_VY = 2   # vertical speed [m/s]
T_AY = 3   # vertical acceleration at the last force evaluation [m/s^2]
T_FX = 4   # x force of the free disks on the block at the last evaluation [N]
T_FY = 5   # y force of the free disks on the block at the last evaluation [N]
T_DRIFT = 6  # horizontal distance moved since the neighbour list was built [m]
T_Y_REF = 7  # height when the neighbour list was built [m]
N_TOP = 8

# --- clock: `clock` (float64 vector) -------------------------------------------------------
C_T = 0            # simulated time [s]
C_PROFILE_T = 1    # time of the last profile sample [s]
N_CLOCK = 2

# --- counters: `counters` (int64 vector) -----------------------------------------------------
K_STEPS = 0        # fixed steps taken since t = 0
K_JUMPS = 1        # free-flight jumps taken since t = 0
K_OVERLAPS = 2     # overlapping pairs at the last force evaluation
K_REBUILDS = 3     # neighbour-list rebuilds
N_COUNTERS = 4

# --- per-pair contact history: `pair_hist[p, :]` -------------------------------------------
H_DMAX = 0   # largest overlap of the current contact [m]
H_D0 = 1     # plastic offset delta_0 [m]
H_S1 = 2     # separation at the previous evaluation [m] (inf = apart)
H_S2 = 3     # separation two evaluations back [m]
H_F = 4      # force at the previous evaluation [N]
N_HIST = 5

# --- per-interval sums: `sums` (float64 vector) ----------------------------------------------
S_TIME = 0          # time covered [s]
S_CONTACT = 1       # time with >= 1 active contact [s]
S_MULTI = 2         # time with a multi-particle contact [s]
S_FX = 3            # sum F_x dt on the top block [N s]
S_FY = 4            # sum F_y dt [N s]
S_FX_MULTI = 5      # sum F_x dt while a multi-particle contact is in progress [N s]
S_FY_MULTI = 6      # sum F_y dt, same [N s]
S_YTOP = 7          # integral of y_top dt [m s]
S_WORK_IN = 8       # work done on the free disks by the walls (and gravity) [J]
S_DISSIPATED = 9    # energy dissipated in contacts [J]
S_MAX_OVERLAP = 10  # largest overlap seen [m]
S_STEPS = 11        # fixed steps taken
S_JUMPS = 12        # free-flight jumps taken
S_PROFILE_T = 13    # total weight of the profile samples [s]
S_MULTI_OVERLAP = 14  # time with some disk overlapping two or more others, force or not [s]
N_SUMS = 15

# --- profile sums per y bin: `profile[b, :]`, weighted by sample time --------------------
Q_COUNT = 0   # disk count x dt [s]
Q_VX = 1      # sum vx dt [m]
Q_VY = 2      # sum vy dt [m]
Q_VX2 = 3     # sum vx^2 dt [m^2/s]
Q_VY2 = 4     # sum vy^2 dt [m^2/s]
N_PROFILE = 5

# --- kernel exit status --------------------------------------------------------------------
OK = 0
FAIL_OVERLAP = 1        # overlap beyond the soft-disk limit
FAIL_NONFINITE = 2      # NaN or inf in the state
FAIL_LEFT_CELL = 3      # a disk crossed a wall row
FAIL_FLEW_OFF = 4       # top block above the ceiling
FAIL_JUMP_OVERLAP = 5   # a free-flight jump landed in overlap
FAIL_LIST_OVERFLOW = 6  # neighbour list capacity exceeded
FAIL_TOP_THROUGH = 7    # top block fell through the free disks
# `info` vector returned with a failure: the offending value and where it happened
I_VALUE = 0
I_INDEX = 1
I_TIME = 2
N_INFO = 3

# --- per-part results of the disk loops: `ws.part_sums[c, :]` ---------------------------------
R_DY = 0        # sum of the y displacements of a move [m]
R_STALE = 1     # 1 if some disk moved more than skin / 2 since the list was built
R_BAD = 2       # first disk that is not finite or outside the cell, -1 if none
N_PART_SUMS = 3
