#include "pipeline/pipeline3d/pipeline3d.hpp"

#include "pipeline/pipeline3d/pipeline3d_impl.hpp"

namespace refmap::pipeline {

using namespace stage3d;

namespace stage3d {

std::string kind_name(prefilter3d::ObjectKind kind) { return postfilter::to_string(kind); }
std::string vote_name(postfilter::Vote vote) { return postfilter::to_string(vote); }

Object3dInfo info_of(const prefilter3d::Object3d& o, std::int64_t sweep_index) {
  Object3dInfo info;
  info.id = o.id;
  info.kind = kind_name(o.kind);
  info.confidence = o.confidence;
  info.corners = o.corners;
  info.normal = o.rect.normal;
  info.width_m = o.rect.width_m;
  info.height_m = o.rect.height_m;
  info.intensity_factor = {vote_name(o.votes.intensity_factor.vote),
                           o.votes.intensity_factor.value};
  info.backprojection = {vote_name(o.votes.backprojection.vote), o.votes.backprojection.fitness};
  info.variation = {vote_name(o.votes.variation.vote), o.votes.variation.value};
  info.sweeps_seen = 1;
  info.last_sweep = sweep_index;
  return info;
}

Object3dInfo info_of(const postfilter3d::Classified3d& o) {
  Object3dInfo info;
  info.id = static_cast<int>(o.id);
  info.kind = kind_name(o.kind);
  info.confidence = o.confidence;
  info.corners = o.corners;
  info.normal = o.rect.normal;
  info.width_m = o.width_m;
  info.height_m = o.height_m;
  info.intensity_factor = {vote_name(o.votes.intensity_factor.vote),
                           o.votes.intensity_factor.value};
  info.backprojection = {vote_name(o.votes.backprojection.vote), o.votes.backprojection.fitness};
  info.variation = {vote_name(o.votes.variation.vote), o.votes.variation.value};
  info.sweeps_seen = static_cast<std::uint64_t>(std::max(o.sweeps, 0));
  info.last_sweep = o.sweep_indices.empty() ? 0 : o.sweep_indices.back();
  return info;
}

}  // namespace stage3d

namespace {

// The sweep's lines only (the assembler's buffer holds sweep.max_lines), into kept capacity.
void copy_used_lines(const sweep::Sweep& from, std::size_t slots, sweep::Sweep& to) {
  to.index = from.index;
  to.start_ns = from.start_ns;
  to.end_ns = from.end_ns;
  to.start_angle = from.start_angle;
  to.end_angle = from.end_angle;
  to.origin = from.origin;
  to.lines = from.lines;
  to.beams = from.beams;
  to.valid_points = from.valid_points;
  to.points.assign(from.points.begin(), from.points.begin() + static_cast<std::ptrdiff_t>(slots));
}

}  // namespace

namespace {

// Pools hold what can be in flight (see Pipeline2d's pool_size): with Backpressure a buffer is
// always free. Scans: one in the driver, a full channel, the pending ring, one spare.
std::size_t pending_capacity_of(const Pipeline3dOptions& o) {
  // A sweep's scans wait for the trajectory to pass the sweep's end: one whole sweep, plus the
  // lines of the horizontal window on both sides.
  return static_cast<std::size_t>(o.sweep.max_lines) + 32;
}

// The sensor pose the 2D pipeline reports is the scanner's at rig angle 0 (or pi, mirrored):
// the robot is that pose moved back by the axis point and the optical offset along x. The
// offset's y changes sign between 0 and pi, so on average it is zero: left out.
slam::Pose2 sensor_in_robot(const sweep::RigExtrinsics& rig) {
  return {rig.mount.x() + rig.optical_offset.x(), rig.mount.y(), 0.0};
}

}  // namespace

Pipeline3d::Impl::Impl(Pipeline3d& o_, const Pipeline3dOptions& o, motor::RotatingRigMotor* m,
                       scip::ScanSink* sink, const TrajectoryLog* log, SnapshotListener l)
    : owner(o_),
      options(o),
      motor(m),
      horizontal_sink(sink),
      listener(std::move(l)),
      live(o.overload == OverloadPolicy::DropOldest),
      use_postfilter(o.filters && o.postfilter),
      driver_rate(o.constant_rpm, o.constant_start_angle_rad),
      horizontal_window_rad(o.horizontal_window_deg * std::numbers::pi / 180.0),
      pending_capacity(pending_capacity_of(o)),
      scan_pool(o.queue_capacity + pending_capacity + 2),
      scans(o.queue_capacity),
      readings(1024),
      sweep_pool(o.sweep_queue_capacity + 2),
      sweeps(o.sweep_queue_capacity),
      track(1024),
      constant(o.constant_rpm, o.constant_start_angle_rad),
      fixed(o.fixed_pose),
      assembler(o.sweep, o.rig, [this](const sweep::Sweep& s) { on_sweep(s); }),
      prefilter(o.prefilter),
      pending(pending_capacity),
      map(o.map),
      loop(o.loop_closure),
      key_sweeps(o.loop_closure.keyframe_spacing_m),
      history(o.postfilter_options),
      postfilter(o.postfilter_options) {
  if (o.localisation == Localisation::HorizontalLines && log) {
    trajectory.emplace(*log, sensor_in_robot(o.rig));
  }
  mirrored.steps.reserve(kMaxBeams + 360);
}

// --------------------------------------------------------------------------------------------
// Driver thread

void Pipeline3d::Impl::drain_motor() {
  motor::MotorReading reading;
  while (motor->pop_reading(reading)) {
    motor_readings.fetch_add(1, std::memory_order_relaxed);
    const AngleSample sample{
        sweep::RigAngleTrack::sample_time(reading.host_send_ns, reading.host_receive_ns),
        reading.angle_rad, reading.session};
    if (!driver_session_known || reading.session != driver_session) {
      driver_session = reading.session;
      driver_session_known = true;
      recent_count = 0;
    }
    recent[0] = recent[1];
    recent[1] = sample;
    recent_count = std::min(recent_count + 1, 2);
    readings.push(sample);  // a full channel refuses and counts
  }
}

std::optional<double> Pipeline3d::Impl::driver_angle(const scip::TimedScan& timed,
                                                     double offset_s) const {
  if (options.angle_source == RigAngleSource::ConstantRate) {
    return driver_rate.angle_at_sensor(timed.sensor_time_ms, offset_s + options.rig.clock_offset_s);
  }
  // Motor: the readings lag the scan by up to a poll period; extrapolated along the last two
  // (enough to tell a near-horizontal scan plane, not to place beams).
  if (recent_count < 2) return std::nullopt;
  const AngleSample& a = recent[0];
  const AngleSample& b = recent[1];
  if (b.host_time_ns <= a.host_time_ns) return b.angle_rad;
  const double t =
      static_cast<double>(timed.host_time_ns) + (offset_s + options.rig.clock_offset_s) * 1e9;
  const double rate =
      (b.angle_rad - a.angle_rad) / static_cast<double>(b.host_time_ns - a.host_time_ns);
  return b.angle_rad + rate * (t - static_cast<double>(b.host_time_ns));
}

void Pipeline3d::Impl::forward_horizontal(const scip::TimedScan& timed) {
  if (!horizontal_sink) return;
  const std::size_t n = timed.scan.steps.size();
  if (n == 0) return;
  const double step_time =
      geometry.scan_period_s / geometry.angular_resolution * timed.scan.cluster();
  const double mid_offset_s = 0.5 * static_cast<double>(n - 1) * step_time;
  const std::optional<double> angle = driver_angle(timed, mid_offset_s);
  if (!angle) return;
  const double wrapped = std::abs(slam::wrap_angle(*angle));  // [0, pi]
  if (wrapped <= horizontal_window_rad) {
    horizontal_sink->on_scan(timed);
  } else if (std::numbers::pi - wrapped <= horizontal_window_rad) {
    // Upside down: the scanner's left is the robot's right. Mirror the beam order about the front
    // step, so the 2D pipeline sees what an upright scanner would (first step 2 AFRT - last).
    const int cluster = timed.scan.cluster();
    const int count = static_cast<int>(n);
    mirrored.echo = timed.scan.echo;
    mirrored.timestamp_ms = timed.scan.timestamp_ms;
    const int first = timed.scan.first_step();
    const int mirrored_first =
        2 * geometry.front_step - first - (count - 1) * cluster - (cluster - 1);
    mirrored.echo.start_step = mirrored_first;
    mirrored.echo.end_step = mirrored_first + count * cluster - 1;
    mirrored.steps.assign(timed.scan.steps.rbegin(), timed.scan.steps.rend());
    horizontal_sink->on_scan(
        scip::TimedScan{mirrored, timed.host_time_ns, timed.sensor_time_ms, timed.raw_stamp_ms});
    mirrored_count.fetch_add(1, std::memory_order_relaxed);
  } else {
    return;
  }
  forwarded.fetch_add(1, std::memory_order_relaxed);
  // The 2D pipeline's trajectory entry for it will carry this time (its first beam's).
  last_forwarded_ns.store(timed.host_time_ns, std::memory_order_release);
}

// --------------------------------------------------------------------------------------------
// Sweep thread

void Pipeline3d::Impl::drain_readings() {
  while (const auto sample = readings.try_pop()) {
    // A new session restarts the servo's count and leaves a gap: the old track is dropped.
    if (!track_session_known || sample->session != track_session) {
      if (track_session_known) motor_sessions.fetch_add(1, std::memory_order_relaxed);
      track.clear();
      track_session = sample->session;
      track_session_known = true;
    }
    track.add({sample->host_time_ns, sample->angle_rad});
  }
}

void Pipeline3d::Impl::place(const LaserScan& scan) {
  if (options.angle_source == RigAngleSource::ConstantRate) {
    if (!constant.started()) constant.anchor(first_sensor_ms.load(std::memory_order_acquire));
    constant.begin_scan(scan.host_time_ns, scan.sensor_time_ms);
  }
  prefilter_us_in_add = 0.0;
  const auto start = std::chrono::steady_clock::now();
  assembler.add(scan, angle_provider(), pose_source());
  assembly_latency.record(std::max(0.0, elapsed_us(start) - prefilter_us_in_add));
  const sweep::SweepCounters& c = assembler.counters();
  sc_scans.store(c.scans, std::memory_order_relaxed);
  sc_sweeps.store(c.sweeps, std::memory_order_relaxed);
  sc_no_angle.store(c.beams_without_angle, std::memory_order_relaxed);
  sc_no_pose.store(c.beams_without_pose, std::memory_order_relaxed);
  sc_over.store(c.lines_over_capacity, std::memory_order_relaxed);
}

bool Pipeline3d::Impl::place_front(Urgency urgency) {
  LaserScan* scan = pending.front();
  const std::int64_t end = scan_end_ns(*scan);
  auto done = [&] {
    pending.pop_front();
    scan_pool.release(scan);
    pending_depth.store(pending.size(), std::memory_order_relaxed);
    return true;
  };
  if (options.angle_source == RigAngleSource::Motor && !track.covers(end)) {
    if (urgency == Urgency::kNormal) return false;
    // No reading reaches it and none will in time (the end of the stream, or a whole sweep of
    // scans waiting): its beams cannot be placed.
    scans_without_angle.fetch_add(1, std::memory_order_relaxed);
    return done();
  }
  bool hold = false;
  if (trajectory && !trajectory->covers(end)) {
    if (urgency == Urgency::kNormal) return false;
    // The 2D pipeline has been handed every horizontal scan up to last_forwarded_ns: wait (wall
    // time, bounded) until its trajectory has them; beyond that no pose can come.
    const std::int64_t target = std::min(end, last_forwarded_ns.load(std::memory_order_acquire));
    if (target > gave_up_target && !trajectory->covers(target)) {
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::milliseconds(options.pose_wait_ms);
      while (!trajectory->covers(target) && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (!trajectory->covers(target)) {
        pose_timeouts.fetch_add(1, std::memory_order_relaxed);
        gave_up_target = target;
      }
    }
    if (!trajectory->covers(end)) {
      hold = true;
      pose_extrapolated.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (trajectory) trajectory->hold_newest(hold);
  place(*scan);
  if (trajectory) trajectory->hold_newest(false);
  return done();
}

void Pipeline3d::Impl::run_sweeps() {
  auto take = [&]() -> std::optional<LaserScan*> {
    if (live)
      return scans.pop_newest(options.live_scan_backlog,
                              [&](LaserScan* stale) { scan_pool.release(stale); });
    return scans.pop_wait();
  };
  for (;;) {
    drain_readings();
    {
      const BusyMark busy(sweep_busy_since);
      while (!pending.empty() && place_front(pending.full() ? Urgency::kFull : Urgency::kNormal)) {
      }
    }
    if (pending.full()) continue;  // kFull always places or drops the front
    const auto next = take();
    if (!next) break;
    pending.push_back(*next);
    pending_depth.store(pending.size(), std::memory_order_relaxed);
  }
  const BusyMark busy(sweep_busy_since);
  drain_readings();
  while (!pending.empty()) place_front(Urgency::kFinal);
  // The sweep in progress: its lines were placed with the poses known by now.
  if (trajectory) trajectory->hold_newest(true);
  assembler.flush();
  if (trajectory) trajectory->hold_newest(false);
  sc_sweeps.store(assembler.counters().sweeps, std::memory_order_relaxed);
  sweeps.close();
}

void Pipeline3d::Impl::on_sweep(const sweep::Sweep& sw) {
  FilteredSweep* f = sweep_pool.acquire();
  if (!f) {
    sweeps_no_buffer.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  const std::size_t slots =
      static_cast<std::size_t>(sw.lines) * static_cast<std::size_t>(sw.beams) * kMaxEchoesPerBeam;
  f->index = sw.index;
  f->start_ns = sw.start_ns;
  f->end_ns = sw.end_ns;
  f->origin = sw.origin;
  f->mapping.clear();
  f->cloud.clear();
  f->objects.clear();
  f->for_history = false;
  double filter_us = 0.0;
  if (options.filters) {
    prefilter.filter(sw, pose_source(), f->result);
    if (use_postfilter) {
      f->line_origins = postfilter3d::line_origins(sw, pose_source(), options.rig);
      if (const auto known = known_mirrors.load(); known && !known->empty()) {
        known_mirror_echoes.fetch_add(
            postfilter3d::mark_through_known_mirrors(sw, f->line_origins, *known, f->result.labels),
            std::memory_order_relaxed);
      }
    }
    filter_us = elapsed_us(start);
    prefilter_latency.record(filter_us);
    const prefilter3d::Prefilter3dCounters& c = f->result.counters;
    echoes.fetch_add(c.echoes, std::memory_order_relaxed);
    out_of_range.fetch_add(c.out_of_range, std::memory_order_relaxed);
    robot_body.fetch_add(c.robot_body, std::memory_order_relaxed);
    outliers.fetch_add(c.outliers, std::memory_order_relaxed);
    surface.fetch_add(c.surface, std::memory_order_relaxed);
    affected.fetch_add(c.affected, std::memory_order_relaxed);
    valid.fetch_add(c.valid, std::memory_order_relaxed);
    invalid.fetch_add(c.invalid, std::memory_order_relaxed);
    objects.fetch_add(f->result.objects.size(), std::memory_order_relaxed);
    for (std::size_t i = 0; i < slots; ++i) {
      const sweep::SweepPoint& p = sw.points[i];
      const EchoLabel label = f->result.labels[i];
      if (p.range <= 0.0f || label == EchoLabel::kInvalid) continue;
      f->cloud.push_back({p.x, p.y, p.z, p.intensity, label});
      // As in 2D: valid and surface echoes are mapped, affected ones wait for classification.
      if (label != EchoLabel::kAffected) f->mapping.emplace_back(p.x, p.y, p.z);
    }
    for (const prefilter3d::Object3d& o : f->result.objects)
      f->objects.push_back(info_of(o, sw.index));
    if (use_postfilter) {
      f->for_history = true;
      copy_used_lines(sw, slots, f->sweep);
    }
  } else {
    // The naive baseline: every placed echo.
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < slots; ++i) {
      const sweep::SweepPoint& p = sw.points[i];
      if (p.range <= 0.0f) continue;
      f->cloud.push_back({p.x, p.y, p.z, p.intensity, EchoLabel::kValid});
      f->mapping.emplace_back(p.x, p.y, p.z);
      ++n;
    }
    echoes.fetch_add(n, std::memory_order_relaxed);
    valid.fetch_add(n, std::memory_order_relaxed);
  }
  const double us = elapsed_us(start);
  handoff_latency.record(us - filter_us);
  prefilter_us_in_add += us;
  const bool queued = live ? sweeps.push(f) : sweeps.push_wait(f);
  if (!queued) sweep_pool.release(f);
}

// --------------------------------------------------------------------------------------------
// Pipeline3d

Pipeline3d::Pipeline3d(const Pipeline3dOptions& options, motor::RotatingRigMotor* motor,
                       scip::ScanSink* horizontal_sink, const TrajectoryLog* poses,
                       SnapshotListener listener)
    : options_(options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument(problem);
  if (options.angle_source == RigAngleSource::Motor && motor == nullptr) {
    throw std::invalid_argument("pipeline3d.angle_source = motor: no motor given");
  }
  impl_ =
      std::make_unique<Impl>(*this, options, motor, horizontal_sink, poses, std::move(listener));
  impl_->sweep_thread = std::thread([this] { impl_->run_sweeps(); });
  impl_->map_thread = std::thread([this] { impl_->run_map(); });
}

Pipeline3d::~Pipeline3d() { finish(); }

void Pipeline3d::on_device(const scip::DeviceInfo& device) {
  SensorGeometry& g = impl_->geometry;
  if (device.params.angular_resolution > 0) g.angular_resolution = device.params.angular_resolution;
  if (device.params.front_step > 0) g.front_step = device.params.front_step;
  if (device.params.dmin_mm > 0) g.dmin_mm = static_cast<std::uint32_t>(device.params.dmin_mm);
  if (device.params.scan_rpm > 0) g.scan_period_s = 60.0 / device.params.scan_rpm;
  if (impl_->horizontal_sink) impl_->horizontal_sink->on_device(device);
}

void Pipeline3d::on_link(scip::LinkState state) {
  if (impl_->horizontal_sink) impl_->horizontal_sink->on_link(state);
}

void Pipeline3d::on_scan(const scip::TimedScan& timed) {
  if (finished_.load(std::memory_order_acquire)) return;
  Impl& d = *impl_;
  d.scans_in.fetch_add(1, std::memory_order_relaxed);
  if (!d.have_first) {
    d.first_sensor_ms.store(timed.sensor_time_ms, std::memory_order_release);
    d.driver_rate.anchor(timed.sensor_time_ms);
    d.have_first = true;
  }
  if (d.options.angle_source == RigAngleSource::Motor) d.drain_motor();
  // The 2D pipeline first: its latency does not wait for the 3D path.
  d.forward_horizontal(timed);
  LaserScan* scan = d.scan_pool.acquire();
  if (!scan) {
    d.no_buffer.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  to_laser_scan(timed.scan, d.geometry, d.sequence++, timed.host_time_ns, timed.sensor_time_ms,
                *scan);
  const bool queued = d.live ? d.scans.push(scan) : d.scans.push_wait(scan);
  if (!queued) d.scan_pool.release(scan);
}

void Pipeline3d::finish() {
  if (finished_.exchange(true)) return;
  Impl& d = *impl_;
  // Readings that came after the last scan still place its beams.
  if (d.options.angle_source == RigAngleSource::Motor) d.drain_motor();
  d.scans.close();
  if (d.sweep_thread.joinable()) d.sweep_thread.join();
  if (d.map_thread.joinable()) d.map_thread.join();
}

const slam3d::OccupancyMap3d* Pipeline3d::map() const {
  return finished_.load(std::memory_order_acquire) ? &impl_->map : nullptr;
}

std::chrono::nanoseconds Pipeline3d::stalled_for() const {
  const std::int64_t now = steady_now_ns();
  std::int64_t longest = 0;
  for (const auto* since : {&impl_->sweep_busy_since, &impl_->map_busy_since}) {
    const std::int64_t t = since->load(std::memory_order_relaxed);
    if (t != 0) longest = std::max(longest, now - t);
  }
  return std::chrono::nanoseconds(longest);
}

Pipeline3dStats Pipeline3d::stats() const {
  const Impl& d = *impl_;
  auto get = [](const auto& a) { return a.load(std::memory_order_relaxed); };
  Pipeline3dStats s;
  s.scans_in = get(d.scans_in);
  s.scans_dropped = get(d.no_buffer) + d.scans.dropped() + d.scans.refused();
  s.sweeps = get(d.sweeps_done);
  s.sweeps_dropped = get(d.sweeps_no_buffer) + d.sweeps.dropped() + d.sweeps.refused();
  s.scan_queue_depth = d.scans.depth();
  s.pending_scans = get(d.pending_depth);
  s.assembly = d.assembly_latency.summary();
  s.prefilter = d.prefilter_latency.summary();
  s.insertion = d.insertion_latency.summary();
  s.postfilter = d.postfilter_latency.summary();
  s.handoff = d.handoff_latency.summary();
  s.publish = d.publish_latency.summary();
  s.binary_encodings = get(d.binary_encodings);
  s.occupied_encodings = get(d.occupied_encodings);
  s.sweep_counters = {get(d.sc_scans), get(d.sc_sweeps), get(d.sc_no_angle), get(d.sc_no_pose),
                      get(d.sc_over)};
  s.echoes = get(d.echoes);
  s.out_of_range = get(d.out_of_range);
  s.robot_body = get(d.robot_body);
  s.outliers = get(d.outliers);
  s.surface = get(d.surface);
  s.affected = get(d.affected);
  s.valid = get(d.valid);
  s.invalid = get(d.invalid);
  s.objects = get(d.objects);
  s.motor_readings = get(d.motor_readings);
  s.motor_readings_dropped = d.readings.refused();
  s.motor_sessions = get(d.motor_sessions);
  s.scans_without_angle = get(d.scans_without_angle);
  s.horizontal_forwarded = get(d.forwarded);
  s.horizontal_mirrored = get(d.mirrored_count);
  s.pose_timeouts = get(d.pose_timeouts);
  s.pose_extrapolated = get(d.pose_extrapolated);
  s.postfilter_runs = get(d.postfilter_runs);
  s.loop_closures = get(d.loop_closures);
  s.postfilter_objects = get(d.postfilter_objects);
  s.known_mirror_echoes = get(d.known_mirror_echoes);
  s.sweeps_not_kept = get(d.sweeps_not_kept);
  s.stop_runs = get(d.stop_runs);
  s.evidence_sweeps = get(d.evidence_sweeps);
  s.map_update = {get(d.mu_surface), get(d.mu_cleared), get(d.mu_reflected), get(d.mu_glass),
                  get(d.mu_viewpoints)};
  s.history_bytes = get(d.history_bytes);
  s.map_bytes = get(d.map_bytes);
  return s;
}

}  // namespace refmap::pipeline