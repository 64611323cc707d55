# The built-in `humanlike` cohort of synthetic_demos (docs/simulator.md):
# the distributions each participant's style is drawn from, once per
# participant from the cohort seed, and the camera-like tracking their
# recordings go through. Compiled into the plugin as data; a pipeline
# overrides any entry with `stages.demos.params.humanlike` (same keys).
#
# A value is either a constant or a distribution:
#   {uniform: [lo, hi]}                 uniform
#   {normal: [mean, sd], range: [lo, hi]} normal, clamped to the range
#   {chance: p}                         true with probability p
#   {choice: {VALUE: p, ...}}           one of the values (p sum to 1)
# Each comment says where the value comes from: the paper (section) or
# "assumed" (the paper reports nothing about it; an ordinary human figure).
humanlike: 1

participant:
  # --- the task as the second study's participants did it (§4.3.2) --------
  sequence_choice: first        # the trash task without the lid (Figure 6A; the lid is §4.3.6)
  placement:                    # 6 of 20 varied the placement on purpose, 3 of 22 within
    choice: {stratified: 0.3, marginal: 0.136, random: 0.564}   # < 10 cm (§4.2, Figure 3B)
  placement_noise: 0.003        # assumed (as the careful profile)
  fixed_start: true             # start and end close to the gripper (§4.3.2, Figure 4A) ...
  start_noise: {uniform: [0.01, 0.03]}   # ... placed by eye: a few cm (assumed)
  start_above_first_target: {chance: 0.05}  # a missing action: the hand already above the
                                # first object, its reach not shown (§4.3.1: "some" in the
                                # pilot; the fixed start was to stop it; 1 in 20 assumed)
  above_height: {uniform: [0.03, 0.08]}     # assumed
  idle_s: {uniform: [0.5, 1.5]}  # still before the first move (assumed)

  # --- speed and style --------------------------------------------------
  speed: {normal: [0.22, 0.05], range: [0.12, 0.35]}  # m/s; "slow movements" were asked
                                # (§4.2); mean as the careful profile, spread assumed
  speed_variation:              # per demonstration; 6 of 20 varied speed (§4.2)
    choice: {0.05: 0.7, 0.25: 0.3}
  robot_like: {chance: 0.4545}  # 10 of 22 adapted their moves to a robot (§4.2): lift,
                                # traverse, lower, one axis at a time with rounded corners
  velocity_skew: {uniform: [0.75, 1.0]}  # < 1: peak speed early, long homing phase of a
                                # reach (assumed; human reaches are asymmetric)
  curvature: {uniform: [0.02, 0.10]}     # sideways bulge / path length (assumed)
  trajectory_variation:         # per-demo spread of curvature, lift, approach; 7 of 20
    choice: {0.2: 0.65, 1.0: 0.35}       # varied their trajectories (§4.2)
  lift: {uniform: [0.04, 0.15]}  # carried object lifted this far above the higher end, m (assumed)
  end_precision: {uniform: [0.002, 0.006]}  # sd of where a free move ends, m (assumed)
  tremor: {uniform: [0.0005, 0.0015]}       # sd of the hand's tremor, m (assumed)
  hand_scale: {normal: [1.0, 0.06], range: [0.85, 1.15]}  # wrist-to-pinch length relative to
                                # the gripper's wrist offset (assumed: adult hand length sd ~6 %)

  # --- grasp and release: where a person puts the hand ------------------
  approach_tilt_deg: {uniform: [0, 60]}   # hand from above (0) to from the side (assumed)
  approach_distance: {uniform: [0.03, 0.10]}  # pre-grasp via point before the object, m (assumed)
  grasp_height: {uniform: [0.35, 0.85]}   # pinch height on the object, fraction of its height
                                # (assumed; the robot's primitive grasps at a fixed point)
  grasp_variation:              # per-demo spread of tilt, height and approach direction;
    choice: {0.1: 0.55, 1.0: 0.45}       # 9 of 20 varied grasp and release (§4.2)
  open_width: {uniform: [0.10, 0.14]}    # open hand, thumb-index, m: "wide open" as instructed
                                # (§4.3.2); 0.14 = the mapped open gripper (§4.3.3)
  marginal_opening: {chance: 0.25}  # opens only a little beyond the object: for 5 of 20 the
                                # finger distance was no post-condition of Grasp-Trash (§4.3.2)
  marginal_margin: {uniform: [0.01, 0.03]}  # that opening beyond the object's width, m (assumed)
  fingertip_pad: 0.005          # as the gripper's pads
  close_duration: {uniform: [0.3, 0.8]}   # s (assumed)
  open_duration: {uniform: [0.3, 0.8]}    # s (assumed)
  hold_s: {uniform: [0.2, 0.8]}           # stillness after an action, s (assumed)
  release_clearance: {uniform: [0.02, 0.15]}  # object's bottom above the container's rim at
                                # release, m (assumed; the robot releases 35 cm above the can)
  release_variation:            # per-demo spread of the release height; 1 participant varied
    choice: {0.2: 0.95, 1.0: 0.05}       # the height on purpose (§4.2)
  release_offset: {uniform: [0.005, 0.03]}   # sd of the release point off the container's
                                # centre, m (assumed)
  linger_s: {uniform: [0.3, 2.0]}  # the hand left near the object after the last release,
                                # before the way back, s (assumed)

  # --- imperfections: rates per move, grasp or demonstration (assumed unless cited) --
  pause_rate: {uniform: [0.0, 0.3]}       # per move: still a while before starting
  pause_s: {uniform: [0.2, 1.0]}
  hesitation_rate: {uniform: [0.0, 0.25]} # per move: stops part-way, then goes on
  overshoot_rate: {uniform: [0.0, 0.3]}   # per move: overshoots the end and corrects
  overshoot: {uniform: [0.01, 0.04]}      # m
  regrasp_rate:                 # per grasp: closes, opens a little, shifts, closes again
    choice: {0: 0.7, 0.5: 0.3}
  missed_grasp_rate: 0.05       # per demonstration: the first grasp closes beside the object;
                                # the reach and the grasp are shown again (extra actions)
  hand_lost_at_start: {chance: 0.05}  # the hand is not tracked at the start of every demo: the
                                # long-sleeved participant (1 of 20, §4.3.2)
  hand_lost_s: {uniform: [1.0, 3.0]}

# Camera-like tracking (MediaPipe hand landmarks, ArUco + CMT object poses,
# §3.1), applied to every humanlike recording instead of the plugin's
# `tracking` params.
tracking:
  hand:
    jitter: 0.004               # sd per frame, m (assumed: MediaPipe 3D landmarks, mm-scale)
    drift: 0.003                # sd of a slowly varying bias (depth), m (assumed)
    drift_time_s: 1.0           # its correlation time (assumed)
    dropout_rate: 0.004         # per frame: a run of lost frames starts (assumed)
    dropout_frames: [2, 12]
    outlier_rate: 0.002         # per frame: a landmark jumps (assumed)
    outlier_size: 0.05          # m
  object:
    jitter: 0.002               # m (assumed: ArUco pose at ~1 m)
    drift: 0.001
    drift_time_s: 2.0
    dropout_rate: 0.002
    dropout_frames: [1, 5]
    outlier_rate: 0.001
    outlier_size: 0.03
    blur_speed: 0.4             # m/s: faster than this the marker blurs (§3.1) ...
    blur_loss: 0.3              # ... and is lost with this chance per frame; the tracker
                                # (CMT) then predicts: the last position is held
    occluded_misdetection: 0.117  # per demo: an object inside a container is detected at a
                                # wrong place (7 of 60 demonstrations, §4.3.2, Figure 7B)
    misdetection_offset: 0.08   # m, how far off (assumed: about the container's radius)
