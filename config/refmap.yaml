# refmapd configuration: every tunable of the 2D and 3D paths (docs/configuration.md has units and ranges).
# Defaults are the thesis' parameters (appendix A) where it gives one; "refmap" marks refmap's own.
# Unknown keys, wrong types and values out of range stop refmapd with a one-line message.
# A file may leave keys out (they keep these values); `refmapd --print-config` shows the result.
# Install as /etc/refmap/refmap.yaml, or pass --config FILE; --set KEY=VALUE overrides one key.

mode: scanner                  # refmap: scanner (live UTM-30LX-EW) | replay (replay.file) | sim (spawn refmap-sim)
state_dir: ""                  # refmap: checkpoints and recordings go here ("": none; the unit passes --state-dir)
record: false                  # refmap: record the live session (capture format) in state_dir/recordings

scanner:
  host: 192.168.0.10           # UTM-30LX-EW factory address (not in appendix A)
  port: 10940                  # UTM-30LX-EW factory port (not in appendix A)
  command: NE0000108001000     # appendix A.1: 1081 scan points, echoes 1-2 with intensity (A.2: publish_multiecho, publish_intensity true)
  connect_timeout_ms: 2000     # refmap
  reply_timeout_ms: 1000       # refmap: handshake replies
  stall_timeout_ms: 1000       # refmap: no scan for this long (40 scans at 25 ms) = fault, reconnect
  reconnect_max_s: 1           # refmap: reconnect backoff doubles from 0.1 s up to this: a returning scanner streams within ~1 s
  time_sync: true              # refmap: SCIP TM clock sync (appendix A.2: calibrate_time false is the ROS driver's latency calibration)
  time_sync_queries: 10        # refmap: TM1 queries per sync

prefilter2d:                   # 2D Pre-Filter, thesis Algorithm 9 (appendix A.5.1)
  range_min_m: 0.3             # appendix A: minMeasureDistance 300 mm
  range_max_m: 60.0            # appendix A: maxMeasureDistance 60000 mm
  sparse_window_beams: 1       # refmap: removeSparsePoints() window (0: off)
  sparse_min_neighbours: 1     # refmap
  jump_min_m: 0.05             # refmap
  jump_max_incidence_rad: 1.3089969  # refmap: 75 degrees
  mixed_pixel_m: 0.05          # refmap: mixed pixels near one surface (0: off)
  echo_difference_m: 0.05      # appendix A: substract_threshold_dist
  min_surface_points: 30       # appendix A: ransac_points2fit
  ransac_iterations: 100       # appendix A: ransac_iterations
  ransac_threshold_m: 0.04     # appendix A: ransac_threshold
  min_object_points: 10        # refmap
  object_max_gap_m: 0.3        # refmap
  max_objects: 8               # appendix A: multiline true (1 would be multiline false)
  seed: 0x5EEDF1173E2D         # refmap: RANSAC seed, mixed with the scan sequence number
  plane_epsilon_m: 0.05        # appendix A: particlefilter_threshold_dist_mirror
  sector_margin_rad: 0.043633231  # appendix A: particlefilter_threshold_angle 10 steps = 2.5 degrees

slam2d:                        # TSD-SLAM, thesis section 4.4 (appendix A.7.3)
  size_exp: 11                 # appendix A: map_size 11 (2^11 cells a side): the initial extent; the map grows past it
  map_max_mb: 0                # refmap: memory cap of the 2D map in MiB (0: none); refused cell updates are counted
  cell_size_m: 0.025           # appendix A: cellsize 0.015 m; refmap 0.025 (12.8 KiB per m2 seen)
  truncation_cells: 10         # appendix A: truncation_radius 10
  noise_m: 0.05                # appendix A: zrand 0.05 m
  max_weight: 20               # refmap: weight cap (bounded memory, dynamic map)
  keep_free_behind_surface: true  # the band behind a surface does not overwrite known free cells (thin walls seen from both sides)
  behind_tail_min_factor: 0.3  # new cells behind a surface only where the weight factor is >= this (~13 cm)
  min_range_m: 0.0             # appendix A: min_range 0.0 m
  max_range_m: 30.0            # appendix A: max_range 30.0 m
  model_angle_margin_rad: 0.35  # refmap: model raycast beyond the field of view (20 degrees)
  model_oversampling: 1        # refmap: model rays per beam
  max_correction_translation_m: 1.0  # appendix A: reg_trs_max 1.0 m
  max_correction_sin_rotation: 0.5   # appendix A: reg_sin_rot_max 0.5
  motion_damping: 1.0          # refmap: constant-velocity prediction factor
  deskew: false                # refmap: each beam into the frame of beam 0 at the last scans' velocity (rolling shutter); off for now, docs/eval.md
  push_min_translation_m: 0.05  # refmap: epsilon_move of Algorithm 3
  push_min_rotation_rad: 0.035  # refmap: 2 degrees
  icp_max_iterations: 80       # appendix A: icp_iterations 80
  icp_max_correspondence_m: 0.3  # refmap
  icp_kernel_start_m: 0.15     # refmap: Geman-McClure scale at the first iteration
  icp_kernel_min_m: 0.03       # refmap: smallest scale
  icp_kernel_decay: 0.8        # refmap: scale factor per iteration
  icp_inlier_distance_m: 0.05  # refmap
  icp_converged_translation_m: 0.0001  # refmap: stop when an update is below this ...
  icp_converged_rotation_rad: 0.0001   # refmap: ... and this
  coarse_search: on_poor_fit   # refmap: never | on_poor_fit | always
  good_fit: 0.6                # refmap: inlier fraction that skips the coarse search
  degenerate_ratio: 0.05       # a pose direction constrained less than this times the strongest keeps the prediction (corridors); 0: off
  degenerate_conflict_margin: 0.02  # ... when the held pose puts at most this share more points into known free space
  conflict_weight: 1.0         # comparing registrations: inlier share minus this times the share landing in known free space
  min_inlier_fraction: 0.25    # refmap: below this a registration is rejected
  min_correspondences: 20      # refmap
  coarse_window_translation_m: 1.5  # refmap: correlative search window around the prediction, each axis
  coarse_window_rotation_rad: 0.785 # refmap: 45 deg
  coarse_search_max_range_m: 15.0   # refmap: the coarse and wide searches ignore longer points
  coarse_search_range_weight: false # refmap: weight their points by range (distant corridor ends count for their length)
  wide_search: true            # refmap: a wide correlative search when the local registration is rejected, and while lost
  wide_search_translation_m: 2.0  # refmap: its half-width at one scan interval since the last accepted scan ...
  wide_search_rotation_rad: 1.5708  # refmap: ... 90 deg; both grow with the intervals since then ...
  wide_search_max_translation_m: 4.0  # refmap: ... up to this ...
  wide_search_max_rotation_rad: 3.1416  # refmap: ... and this (the whole circle)
  wide_search_ambiguous_fit: 0.6  # refmap: an accepted fit below this inlier share is searched too (good_fit's; 0: only rejections)
  wide_search_min_fit: 0.6     # refmap: a wide-search pose needs this inlier share less its share in known free space
  wide_search_better_fit_margin: 0.05  # refmap: ... and replaced when the wide pose fits better by this
  lost_after_rejections: 3     # refmap: consecutive rejections that make the track lost (one warning)
  lost_after_s: 5.0            # refmap: ... or this long without an accepted scan
  model_refresh_translation_m: 0.1  # refmap: raycast the model again after this predicted move (or a push)
  model_refresh_rotation_rad: 0.05  # refmap: ~3 deg
  registration_point_spacing_m: 0.015 # refmap: scan points registered at least this far apart (0: all)
  model_point_spacing_m: 0.025  # refmap: model points at least one cell apart

pipeline:
  filters: true                # refmap: false maps echo 1 unfiltered (the baseline, --filters off)
  overload: auto               # refmap: auto | drop | wait (auto: drop live, wait on replay)
  queue_capacity: 8            # refmap: scans per channel
  live_backlog: 2              # refmap: scans allowed to wait before dropping (drop)
  snapshot_every_scans: 40     # refmap: map snapshot period (0: at the end only)

replay:                        # mode replay
  file: ""                     # capture file (docs/capture-format.md) or plain SCIP byte file
  paced: false                 # true: at the recorded times; false: as fast as the pipeline goes (lossless)
  speed: 1                     # paced: recorded seconds per host second
  loop: false                  # start again at the end

sim:                           # mode sim: refmapd runs refmap-sim and streams from it
  scene: corridor-glass        # a bundled scene (office-mirror, corridor-glass, drive-by) or a scene file
  speed: 1                     # scene seconds per host second
  loop: true                   # repeat the trajectory
  binary: ""                   # refmap-sim to run ("": next to refmapd, then PATH)

http:                          # live map server, docs/api.md
  enabled: true
  address: 127.0.0.1           # loopback only; 0.0.0.0 to serve the robot's network
  port: 8080                   # 0: any free port
  token: ""                    # bearer token required by POST endpoints ("": none)
  allow_unauthenticated: false # true: serve a non-loopback address without a token (refused at start otherwise)
  allowed_origins: []          # browser origins (http://host:port) that may POST and read via CORS; others: 403 on POST
  max_header_bytes: 8192       # larger request headers: 431
  max_body_bytes: 65536        # larger request bodies: 413
  max_connections: 64          # more at once: 503
  max_connections_per_address: 16  # HTTP + WebSocket from one client address; more: closed at accept
  request_head_timeout_s: 5    # request line + headers must arrive within this, else the connection is closed
  idle_timeout_s: 30           # a kept-alive connection may idle this long between requests
  rate_limit_per_s: 50         # requests per second per client address (token bucket): 429 beyond
  rate_burst: 100              # bucket size
  live_map_rate_hz: 1          # WebSocket map updates at most this often
  live_queue_frames: 64        # frames waiting per WebSocket client before frames are dropped
  live_drop_limit: 256         # frames dropped before a slow client is disconnected
  map3d_wait_s: 10             # 3D: map3d.bt / cloud.pcd?source=map wait this long for the next sweep's encoding (0: newest at once)

postfilter:                    # thesis 6.1.3-6.1.5 (docs/postfilter.md)
  enabled: true                # keep the scan history, find and classify mirrors and glass
  loop_closure: true           # appendix A.4: a return within 0.5 m of a pose 500 poses older starts the filter chain
  map_update: true             # classified objects update the map (docs/map-update.md)
  update_cells_per_scan: 20000 # live: cells of a map update written between two scans (0: no limit)
  history_max_mb: 128          # the history's memory budget, oldest scans compacted first (0: unbounded)

postfilter2d:                  # the 2D Post-Filter's filter chain (appendix A.5.3; docs/postfilter.md)
  keep_margin_m: 0.5           # valid points kept near (possible) objects, segment stretched by this
  valid_cell_m: 0.05           # world grid of valid points: the back-projection's target
  ransac_threshold_m: 0.04     # A.5.3 ransac_threshold
  ransac_iterations: 200       # A.5.3 ransac_iterations 100, doubled: the history has far more points
  min_object_points: 20        # A.5.3 ransac_points2fit
  min_supporting_scans: 3      # distinct scans an object needs
  min_length_m: 0.10           # shorter runs are corner artefacts
  corner_gap_m: 0.15           # A.5.3 thres_mirrorcorner: gap that separates objects on one line
  merge_angle_rad: 0.0872665   # 5 deg: collinear for merging
  max_objects: 32
  seed: 0x9057F117E2D          # RANSAC stream (reproducible runs)
  plane_epsilon_m: 0.05        # A.5.3 thres_mirrorline: "on the line" along the beam
  sector_margin_rad: 0.004363323  # one beam step per side (the thesis' 2.5 deg suits one scan's line)
  min_vote_points: 10          # a vote with fewer points abstains
  intensity_factor_threshold: 1.0  # A.6.2 thres_mean_intens_factor: f > 1 glass, else mirror
  intensity_range_exponent: 2.0  # sensor fall-off I ~ r^-p undone by vote 1: eq. 7.5 / refmap-sim; the real UTM-30LX: 0 (docs/simulator.md)
  icp_min_points: 100          # A.6.2 thres_MinPointsICP
  icp_max_translation_m: 0.10  # A.6.2 thres_MaxDistICPTrans
  icp_max_rotation_rad: 0.17453293  # 10 deg, A.6.2 thres_MaxAngleICPTrans
  icp_min_fitness: 0.5         # share of mirrored points matched after convergence
  variation_band: 0.2          # A.6.2 sizeVarFactor
  variation_threshold: 0.4     # A.6.2 threshold_variation_intensity

loop_closure:                  # the Post-Filter's trigger (appendix A.4; docs/postfilter.md)
  radius_m: 0.5                # thres_x = thres_y = thres_z
  min_pose_gap: 500            # checkAfterPoses
  rearm_distance_m: 1.0        # leave this far (per axis) before the next return counts

map_update:                    # how a classified object edits the map (docs/map-update.md)
  segment_margin_m: 0.02       # a beam passes through the object this far beyond its fitted ends
  mirror_shadow: rays          # mirror: rays (the rays through it, never what was seen directly) or region (its end points' shadow, before issue 15; docs/map-update.md)
  erase_margin_m: 0.5          # mirror, region: erase down to the deepest behind point plus this
  max_erase_depth_m: 30        # mirror, region: never deeper (appendix A: max_range 30 m)
  erase_far_mirrored_surfaces: true  # mirror, region: deeper still, erase surfaces whose mirror image is mapped
  keep_real_behind_mirror: true  # mirror, region: keep surfaces in its shadow that no phantom explains (a wall behind a free-standing mirror)

robot:                         # the platform carrying the scanner
  footprint_radius_m: 0.30     # its body around the scanner (m): a Pioneer 3-DX, 455 x 381 mm, scanner at the centre

checkpoint:                    # in state_dir (docs/persistence.md)
  interval_s: 60               # 0: on shutdown only
  resume: false                # start from the last checkpoint

recording:                     # with record: true
  max_file_bytes: 268435456    # rotate to a new capture file past this size (256 MiB)
  max_files: 8                 # keep at most this many (oldest deleted)

watchdog:
  stall_limit_s: 5             # a pipeline stage busy this long on one scan is wedged: no WATCHDOG=1

logging:
  target: auto                 # auto (journal under systemd, else terminal) | journal | terminal
  level: info                  # refmap: trace | debug | info | warn | error | critical | off

# Issue 7: the spun scanner (docs/sweep.md, docs/configuration.md "3D"). Off by default: the 2D path
# runs alone and nothing of the 3D stage exists. On: the scans go to the 3D stage, which hands the
# near-horizontal ones to the 2D pipeline (its trajectory localises the sweeps).
rig:
  enabled: false               # refmap: true turns 3D on (the 2D path alone when false)
  angle_source: motor          # refmap: motor (the Dynamixel, motor.*) | constant_rate (rig.rpm from the first scan)
  rpm: 10                      # appendix A.2: speed 10.0 rpm (constant_rate only; the motor turns at motor.rpm)
  start_angle_rad: 0           # refmap: constant_rate: rig angle at the first scan
  mount: [0, 0, 0.5]           # refmap: a point of the rotation axis in the robot frame (m; z = axis height)
  optical_offset: [0, 0, 0]    # refmap: optical centre from that point, rotating frame (m)
  tilt_rad: 0                  # refmap: scan-plane pitch about the scanner's y axis
  clock_offset_s: 0            # refmap: added to scan times to get the motor readings' host times

motor:                         # the rig's Dynamixel servo, Protocol 2.0 (docs/motor.md); with rig.angle_source: motor
  device: /dev/serial/by-id/usb-FTDI_USB__-__Serial_Converter-if00-port0  # refmap: a stable path (by-id, a udev symlink, or refmap-sim's --motor-pty link)
  baud: 57600                  # XM430 factory baud (address 8)
  id: 1                        # XM430 factory ID
  models: [1000, 1010, 1020, 1030]  # XH430-W210, XH430-W350, XM430-W350, XM430-W210 ([]: any)
  rpm: 10                      # appendix A.2: speed 10.0 rpm (goal velocity 44 x 0.229 rpm)
  poll_period_ms: 20           # refmap: 50 Hz readings
  reply_timeout_ms: 30         # refmap
  retries: 1                   # refmap: resends after a timeout
  max_consecutive_timeouts: 25 # refmap: then the port is reopened
  bus_watchdog_ms: 500         # refmap: the servo stops by itself after this silence (multiple of 20)
  stall_timeout_ms: 1000       # refmap
  stall_min_advance_ticks: 8   # refmap
  temperature_period_ms: 1000  # refmap
  temperature_limit_c: 70      # refmap: torque off at or above
  temperature_hysteresis_c: 5  # refmap: restart at the limit minus this
  reboot_on_hardware_error: true  # refmap
  hardware_error_retry_ms: 2000  # refmap
  reboot_wait_ms: 600          # refmap
  backoff_initial_ms: 100      # refmap: first reconnect delay (doubling)
  backoff_max_ms: 2000         # refmap
  ring_capacity: 1024          # refmap: readings ring (20 s at 50 Hz)

sweep:                         # sweep assembly (docs/sweep.md)
  max_lines: 160               # refmap: lines per half turn kept (10 rpm at 40 Hz: 120)
  min_range_m: 0.1             # refmap: data sheet minimum 0.1 m
  max_range_m: 30              # appendix A: max_range 30 m

prefilter3d:                   # 3D Pre-Filter, thesis Algorithms 14-17 (appendix A.6.1; docs/prefilter3d.md)
  range_min_m: 0.3             # appendix A: min_measure_distance
  range_max_m: 30              # appendix A: max_measure_distance
  box_min_x_m: -0.3            # appendix A: box_min_x_distance (robot frame)
  box_min_y_m: -0.3            # appendix A: box_min_y_distance
  box_min_z_m: -0.1            # appendix A: box_min_z_distance
  box_max_x_m: 0.3             # appendix A: box_max_x_distance
  box_max_y_m: 0.3             # appendix A: box_max_y_distance
  box_max_z_m: 0.3             # appendix A: box_max_z_distance
  outlier_min_neighbours: 30   # appendix A: outlierFilter_minNeighbours
  outlier_radius_m: 0.1        # appendix A: outlierFilter_searchRadius
  outlier_range_aware: true    # refmap: radius and count follow the rig's point spacing (false: the thesis' fixed rule)
  outlier_expected_share: 0.25 # refmap: share of the expected grid neighbours an echo needs
  outlier_floor_neighbours: 3  # refmap: least neighbours asked at any range
  outlier_radius_beam_steps: 4.0  # refmap: the radius grows to this many beam spacings
  beam_step_rad: 0.0043633231 # refmap: the scanner's angular step (2 pi / 1440)
  echo_difference_m: 0.05      # appendix A: substract_threshold_distance
  cluster_tolerance_m: 0.1     # refmap (eps_dist_thres has no value)
  plane_min_points: 100        # appendix A: planeDetection_minAmountPoints
  plane_threshold_m: 0.05      # appendix A: planeDetection_threshold_distance
  plane_max_iterations: 200    # refmap
  max_planes_per_cluster: 3    # refmap
  max_objects: 16              # refmap: per sweep
  merge_angle_rad: 0.0872665   # refmap: 5 degrees
  merge_gap_m: 0.15            # refmap: thres_mirrorcorner
  vision_cone_threshold_m: 0.05  # appendix A: visionCone_threshold
  min_vote_points: 10          # refmap
  range_corrected_factor: true # refmap: I r^p means (false: the thesis' raw means)
  intensity_factor_threshold: 1  # appendix A: thres_mean_intens_factor
  intensity_range_exponent: 2.0  # p: eq. 7.5 / refmap-sim; the real UTM-30LX: 0, no fall-off over 0.3-3.4 m (docs/simulator.md)
  icp_max_translation_m: 0.6   # appendix A: max_Dist_ICP
  icp_max_rotation_rad: 0.175  # appendix A: max_Rot_ICP
  icp_max_fitness: 0.1         # appendix A: fitness_Fct_ICP
  icp_min_points: 100          # refmap
  icp_max_correspondence_m: 0.3  # refmap
  icp_max_iterations: 50       # refmap
  icp_inlier_m: 0.05           # refmap
  icp_min_matched_share: 0.5   # refmap
  icp_max_source_points: 2000  # refmap
  icp_max_target_points: 20000 # refmap
  icp_min_observed_share: 0.5  # refmap
  variation_band: 0.2          # appendix A: sizeVarFactor
  variation_threshold: 0.4     # appendix A: threshold_variation_intensity
  blind_factor_ratio: 2         # refmap: a blind back-projection and split intensity votes: a factor this clear of its threshold decides (0: unknown)

map3d:                         # the OctoMap (appendix A.6 sensor model; docs/map3d.md)
  resolution_m: 0.025          # thesis: 2.5 cm voxels
  prob_hit: 0.8                # appendix A: hit 0.8
  prob_miss: 0.31              # appendix A: miss 0.31
  clamp_min: 0.12              # appendix A: clamping 0.12
  clamp_max: 0.95              # appendix A: clamping 0.95
  max_range_m: 30              # appendix A: 30 m
  insertion: fast              # refmap: fast (OctoMap's map, bit masks) | octomap (its insertPointCloud, the reference) | coarse
  coarse_cell_voxels: 4        # refmap: coarse only: 2, 4 or 8
  coarse_exact_m: 0.25         # refmap: coarse only: carved along its own ray before each end point

postfilter3d:                  # 3D Post-Filter over the sweep history (appendix A.6.2 = A.6.1's values)
  range_min_m: 0.3             # appendix A: min_measure_distance
  range_max_m: 30              # appendix A: max_measure_distance
  box_min_x_m: -0.3            # appendix A: box_min_x_distance (robot frame)
  box_min_y_m: -0.3            # appendix A: box_min_y_distance
  box_min_z_m: -0.1            # appendix A: box_min_z_distance
  box_max_x_m: 0.3             # appendix A: box_max_x_distance
  box_max_y_m: 0.3             # appendix A: box_max_y_distance
  box_max_z_m: 0.3             # appendix A: box_max_z_distance
  outlier_min_neighbours: 30   # appendix A: outlierFilter_minNeighbours
  outlier_radius_m: 0.1        # appendix A: outlierFilter_searchRadius
  echo_difference_m: 0.05      # appendix A: substract_threshold_distance
  cluster_tolerance_m: 0.1     # refmap (eps_dist_thres has no value)
  plane_min_points: 100        # appendix A: planeDetection_minAmountPoints
  plane_threshold_m: 0.05      # appendix A: planeDetection_threshold_distance
  plane_max_iterations: 200    # refmap
  max_planes_per_cluster: 3    # refmap
  vision_cone_threshold_m: 0.05  # appendix A: visionCone_threshold
  min_vote_points: 10          # refmap
  range_corrected_factor: true # refmap: I r^p means (false: the thesis' raw means)
  intensity_factor_threshold: 1  # appendix A: thres_mean_intens_factor
  intensity_range_exponent: 2.0  # p: eq. 7.5 / refmap-sim; the real UTM-30LX: 0, no fall-off over 0.3-3.4 m (docs/simulator.md)
  icp_max_translation_m: 0.6   # appendix A: max_Dist_ICP
  icp_max_rotation_rad: 0.175  # appendix A: max_Rot_ICP
  icp_max_fitness: 0.1         # appendix A: fitness_Fct_ICP
  icp_min_points: 100          # refmap
  icp_max_correspondence_m: 0.3  # refmap
  icp_max_iterations: 50       # refmap
  icp_inlier_m: 0.05           # refmap
  icp_min_matched_share: 0.5   # refmap
  icp_max_source_points: 2000  # refmap
  icp_max_target_points: 20000 # refmap
  icp_min_observed_share: 0.5  # refmap
  variation_band: 0.2          # appendix A: sizeVarFactor
  variation_threshold: 0.4     # appendix A: threshold_variation_intensity
  blind_factor_ratio: 2         # refmap: a blind back-projection and split intensity votes: a factor this clear of its threshold decides (0: unknown)
  max_sweeps: 200              # refmap: history length (about 10 min at 10 rpm)
  valid_cell_m: 0.05           # refmap
  max_valid_cells: 4000000     # refmap: ~64 MB
  max_object_points_per_sweep: 60000  # refmap
  keep_margin_m: 0.5           # refmap (as postfilter2d.keep_margin_m)
  merge_angle_rad: 0.0872665   # refmap: the same plane across sweeps, 5 degrees
  merge_offset_m: 0.05         # refmap
  merge_gap_m: 0.15            # refmap: thres_mirrorcorner
  max_objects: 32              # refmap
  classify:                    # the per-sweep plane search inside the Post-Filter's classification (the Pre-Filter's defaults)
    merge_angle_rad: 0.0872665 # refmap: as prefilter3d.merge_angle_rad (5 degrees)
    merge_gap_m: 0.15          # refmap: as prefilter3d.merge_gap_m
    max_objects: 16            # refmap: as prefilter3d.max_objects (per sweep)
  extent_min_depth_m: 0.15     # refmap
  clear_depth_m: 30            # refmap: cleared behind a mirror at most this deep
  refit_inlier_m: 0.02         # refmap: merged plane refitted on the surface echoes this near it (0: off)
  reflect_fit: true            # refmap: fold mirrored echoes across the plane fitted to the direct view
  reflect_pair_m: 0.15         # refmap: pairing gate to the nearest point seen directly
  reflect_min_pairs: 50        # refmap: fewer pairs keep the mirror's own plane
  reflect_max_angle_rad: 0.0524  # refmap: largest turn of the normal by that fit (3 deg)
  reflect_max_offset_m: 0.05   # refmap: largest shift of the plane by that fit
  self_radius_m: 0.3           # refmap: a folded echo this near its optical centre is the robot: not mapped

pipeline3d:                    # the 3D stage (pipeline/pipeline3d); overload follows pipeline.overload
  filters: true                # refmap: false maps every echo in range (also off with pipeline.filters false / --filters off)
  localisation: horizontal_lines  # refmap: horizontal_lines (2D SLAM on the near-horizontal lines) | fixed (fixed_pose)
  horizontal_window_deg: 2     # refmap: scans this close to horizontal go to the 2D pipeline
  fixed_pose: [0, 0, 0]        # refmap: [x, y, yaw] with localisation fixed
  pose_wait_ms: 5000           # refmap: a sweep waits this long for the 2D trajectory
  queue_capacity: 64           # refmap: scans in front of the sweep thread
  live_scan_backlog: 48        # refmap: drop: scans allowed to wait
  sweep_queue_capacity: 2      # refmap
  snapshot_every_sweeps: 1     # refmap: 0: at the end only; the map's .bt and centres are made only when pulled
  postfilter: true             # refmap: the 3D Post-Filter (with filters)
  loop_closure_radius_m: 0.5   # appendix A.4 thres_x (over sweep origins)
  loop_closure_min_pose_gap: 10  # refmap: sweeps (appendix A.4 checkAfterPoses counts 2D poses)
  loop_closure_rearm_distance_m: 1  # refmap
