// Whole-bed tests: packing fraction of a settled bed, thread-count
// independence (bit-identical), and resume == uninterrupted (bit-identical),
// through the library and through the CLI.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
namespace fs = std::filesystem;

namespace {

DemConfig small_bed(int grains, double side_m) {
  DemConfig c;
  c.bed.grains = grains;
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = side_m;
  c.output.sample_interval_s = 2e-3;
  c.output.snapshot_interval_s = 0.01;
  c.output.checkpoint_interval_s = 1.0;
  c.source_text = "test bed " + std::to_string(grains);
  return c;
}

void expect_same_state(const GrainState& a, const GrainState& b) {
  ASSERT_EQ(a.size(), b.size());
  std::size_t diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff += !(a.position_m[i] == b.position_m[i]) + !(a.velocity_m_s[i] == b.velocity_m_s[i]) +
            !(a.angular_velocity_rad_s[i] == b.angular_velocity_rad_s[i]) +
            !(a.orientation[i] == b.orientation[i]) + !(a.force_N[i] == b.force_N[i]);
  }
  EXPECT_EQ(diff, 0u) << "grain states differ (bitwise)";
}

fs::path Fresh(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("selfcharge_dem_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

// An observer that keeps what a writer would write (tests only).
struct Recorder : RunObserver {
  std::vector<double> kinetic_J, frame_positions;
  std::vector<std::int64_t> collisions, frame_steps;
  void on_sample(const DemRun&, const Sample& row) override {
    kinetic_J.push_back(row.kinetic_J);
    collisions.push_back(row.collisions);
  }
  void on_frame(const DemRun& run) override {
    frame_steps.push_back(static_cast<std::int64_t>(run.sim().step()));
    for (const auto& x : run.sim().state().position_m) frame_positions.insert(frame_positions.end(), {x.x, x.y, x.z});
  }
};

TEST(DemBed, SettledBedHasAPackingFractionOfARandomPacking) {
  // 200 grains, 6 D̄ × 6 D̄: a bed ~5 diameters deep after falling from the
  // lattice. Random packings of frictional polydisperse spheres lie between
  // random loose (≈0.55) and random close (≈0.64) packing.
  DemConfig c = small_bed(200, 0.009);
  c.run.settle_max_s = 0.3;
  c.run.t_end_s = 0.0;
  DemRun run(c);
  EXPECT_TRUE(run.advance(0, nullptr, nullptr));
  const double phi = run.settle().packing_fraction;
  EXPECT_GT(phi, 0.52);
  EXPECT_LT(phi, 0.66);
  // At rest the bed is a stack, its top near N V_grain / (φ A) above the floor.
  const double bed = bed_height(run.sim().state());
  EXPECT_GT(bed, 0.005);
  EXPECT_LT(max_speed(run.sim().state()), 0.05 * run.sim().kick_speed_m_s());
  std::printf("settled bed: phi = %.4f, height %.2f mm, max speed %.3g m/s (%s at %.3f s)\n", phi,
              bed * 1e3, max_speed(run.sim().state()), run.settle().reason.c_str(),
              run.settle().end_s);
}

TEST(DemBed, OneAndTwoThreadsGiveBitIdenticalAgitatedBeds) {
  DemConfig c = small_bed(200, 0.009);
  c.run.settle = false;  // kicks from the first step: many contacts, rebuilds, kicks
  c.execution.parallel_min_grains = 0;  // really run the loops on both threads
  c.run.t_end_s = 0.02;
  omp_set_num_threads(1);
  DemRun one(c);
  Recorder r1, r2;
  one.start(&r1);
  one.advance(0, &r1, nullptr);
  omp_set_num_threads(2);
  DemRun two(c);
  two.start(&r2);
  two.advance(0, &r2, nullptr);
  EXPECT_GT(one.sim().total_contacts(), 100);
  expect_same_state(one.sim().state(), two.sim().state());
  EXPECT_EQ(r1.kinetic_J, r2.kinetic_J);
  EXPECT_EQ(one.sim().total_contacts(), two.sim().total_contacts());
}

// Keeps the last continuation point it is offered, as a checkpoint writer would.
struct CheckpointKeeper : Recorder {
  RunCheckpoint last;
  std::size_t samples_at_last = 0, frames_at_last = 0;
  void on_checkpoint(const DemRun& run) override {
    last = run.checkpoint_state();
    samples_at_last = kinetic_J.size();
    frames_at_last = frame_steps.size();
  }
};

TEST(DemResume, ResumedRunEqualsTheUninterruptedRunBitForBit) {
  DemConfig c = small_bed(120, 0.009);
  // Stop inside the damped settling, resume, cross into agitation. (The
  // settling damping, 50 /s by default, slows the fall from the lattice —
  // terminal speed g/γ = 0.2 m/s — so the checkpoint is taken at 10000 steps,
  // ~35 ms, where the bed has its contacts; undamped, 14 ms sufficed.)
  c.run.settle_max_s = 0.05;
  c.run.t_end_s = 0.03;
  omp_set_num_threads(2);
  DemRun whole(c);
  Recorder rw;
  whole.start(&rw);
  whole.advance(0, &rw, nullptr);

  auto first = std::make_unique<DemRun>(c);
  CheckpointKeeper keep;
  first->start(&keep);
  const std::uint64_t k = 10000;  // ~35 ms: mid-settling, grains in contact
  EXPECT_FALSE(first->advance(k, &keep, nullptr));
  EXPECT_EQ(keep.last.step, k) << "a stop is a continuation point";
  EXPECT_GT(keep.last.contacts.size(), 10u) << "checkpoint should carry contact history";
  first.reset();  // "killed"
  auto resumed = DemRun::from_checkpoint(c, keep.last);
  EXPECT_EQ(resumed->sim().step(), k);
  // The continuation's rows follow the checkpoint's.
  keep.kinetic_J.resize(keep.samples_at_last);
  keep.collisions.resize(keep.samples_at_last);
  keep.frame_steps.resize(keep.frames_at_last);
  keep.frame_positions.resize(keep.frames_at_last * 3 * c.bed.grains);
  EXPECT_TRUE(resumed->advance(0, &keep, nullptr));

  expect_same_state(whole.sim().state(), resumed->sim().state());
  EXPECT_EQ(rw.kinetic_J, keep.kinetic_J);
  EXPECT_EQ(rw.collisions, keep.collisions);
  EXPECT_EQ(rw.frame_positions, keep.frame_positions);
  EXPECT_EQ(whole.settle().end_step, resumed->settle().end_step);
  EXPECT_EQ(whole.sim().contacts().size(), resumed->sim().contacts().size());
}

TEST(DemResume, ACheckpointOfAnotherBedIsRefused) {
  DemConfig c = small_bed(50, 0.009);
  DemRun run(c);
  CheckpointKeeper keep;
  run.advance(10, &keep, nullptr);
  DemConfig other = small_bed(60, 0.009);
  EXPECT_THROW(DemRun::from_checkpoint(other, keep.last), InputError);
}

TEST(DemCli, KilledRunResumedFromTheCommandLineWritesTheSameResult) {
  const fs::path dir = Fresh("cli");
  fs::create_directories(dir);
  {
    // near_far (not the direct reference): its caches, held forces and
    // refresh schedule must all travel through checkpoint.h5.
    std::ofstream(dir / "bed.toml") << "[bed]\ngrains = 60\n[box]\nlx_m = 0.009\n"
                                       "[run]\nsettle_max_s = 0.01\nt_end_s = 0.01\n"
                                       "[electrostatics]\nmethod = \"near_far\"\n"
                                       "near_interval_steps = 4\nfar_interval_steps = 16\n"
                                       "[output]\nsnapshot_interval_s = 0.005\n";
  }
  const std::string bin = SELFCHARGE_BIN, cfg = (dir / "bed.toml").string();
  auto sh = [](const std::string& cmd) { return std::system((cmd + " 2>/dev/null").c_str()); };
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "a").string()), 0);
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "b").string() +
               " --max-steps 3000"), 0);
  EXPECT_FALSE(fs::exists(dir / "b" / "summary.json"));
  ASSERT_TRUE(fs::exists(dir / "b" / "checkpoint.h5"));
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "b").string() + " --resume"), 0);
  io::H5Reader a(dir / "a" / "dem.h5"), b(dir / "b" / "dem.h5");
  // The default config charges (chi_e = eta = 1): the resumed run carries the
  // charge model's state too (electrostatic caches, first-touch rule).
  for (const char* ds : {"/particles/all/position/value", "/particles/all/velocity/value",
                         "/timeseries/kinetic_energy_J", "/timeseries/collisions",
                         "/particles/all/charge/value", "/particles/all/polarisation/value",
                         "/timeseries/q_bar_C", "/timeseries/first_touches",
                         "/observables/abs_charge_C"})
    EXPECT_EQ(a.read(ds).data, b.read(ds).data) << ds;
  const auto sa = io::read_json(dir / "a" / "summary.json"), sb = io::read_json(dir / "b" / "summary.json");
  EXPECT_EQ(sa["steps"], sb["steps"]);
  EXPECT_FALSE(fs::exists(dir / "b" / ".dem.h5.partial")) << "the stream is renamed to dem.h5";
  EXPECT_EQ(sa["rate_log10_per_s"], sb["rate_log10_per_s"]);
  EXPECT_TRUE(sa["rate_log10_per_s"].is_number());
  EXPECT_TRUE(sa["rate_log10_stderr_per_s"].is_number());
  EXPECT_EQ(sa["first_touches"], sb["first_touches"]);
  EXPECT_GT(sa["first_touches"].get<int>(), 0);
  // Charge is conserved by neutralisation (to round-off of the sums).
  EXPECT_NEAR(sa["total_charge_C"]["final"].get<double>(), sa["total_charge_C"]["initial"].get<double>(),
              1e-12 * 60 * 6 * 1e-14);
  EXPECT_TRUE(sa.contains("notes"));
  EXPECT_FALSE(sa.contains("final_grains")) << "only for <= 10 grains";
  // The XDMF names the H5MD datasets ParaView will read.
  std::ifstream x(dir / "a" / "dem.xdmf");
  const std::string xdmf((std::istreambuf_iterator<char>(x)), {});
  EXPECT_NE(xdmf.find("dem.h5:/particles/all/position/value"), std::string::npos);
  EXPECT_NE(xdmf.find("radius_m"), std::string::npos);
  // Resuming with a different config is refused with exit 2, and leaves the run resumable.
  {
    std::ofstream(dir / "other.toml") << "[bed]\ngrains = 61\n";
  }
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "c").string() +
               " --max-steps 1000"), 0);
  EXPECT_EQ(WEXITSTATUS(sh(bin + " -q dem --config " + (dir / "other.toml").string() + " --out " +
                           (dir / "c").string() + " --resume")), 2);
  EXPECT_TRUE(fs::exists(dir / "c" / ".dem.h5.partial"));
  // A second --resume of a finished run is refused with exit 2.
  EXPECT_EQ(WEXITSTATUS(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "b").string() + " --resume")), 2);
  fs::remove_all(dir);
}

TEST(DemNeighbours, CellVerletListFindsExactlyTheContactsOfABruteForceSearch) {
  // Second method: all N² pairs with the minimum image, at many steps of a
  // kicked bed (rebuilds, periodic crossings, flights above the bed).
  DemConfig c = small_bed(150, 0.009);
  c.run.settle = false;
  c.run.t_end_s = 1.0;
  Simulation sim(c);
  sim.set_kicks_enabled(true);
  const double L = c.box.lx_m;
  std::size_t checked = 0;
  for (int k = 1; k <= 50000; ++k) {
    sim.step_forward();
    if (k % 2500) continue;
    const GrainState& s = sim.state();
    std::vector<std::pair<std::uint32_t, std::uint32_t>> brute, listed;
    for (std::uint32_t i = 0; i < s.size(); ++i)
      for (std::uint32_t j = i + 1; j < s.size(); ++j) {
        Vec3 d = s.position_m[j] - s.position_m[i];
        d.x -= L * std::round(d.x / L);
        d.y -= L * std::round(d.y / L);
        const double rr = s.radius_m[i] + s.radius_m[j];
        if (dot(d, d) < rr * rr) brute.push_back({i, j});
      }
    for (const auto& pc : sim.contacts())
      if (pc.j != kWall) listed.push_back({pc.i, pc.j});
    EXPECT_EQ(listed, brute) << "at step " << k;
    checked += brute.size();
  }
  EXPECT_GT(checked, 300u);  // ~660 contacts over the 20 checks
  EXPECT_GT(sim.neighbour_rebuilds(), 20);
}

// Simulation::overlap_quantile_rel: nearest-rank quantiles of δ / min(R_i, R_j)
// over the contacts now, against overlaps set by construction (a row of four
// grains overlapping their neighbours by 5%, 10% and 20% of the smaller
// radius, and one more resting 2% into the floor).
TEST(DemOverlap, QuantilesOfTheOverlapsAreThoseOfTheScene) {
  const double R = 0.00075, r = 0.0006;
  DemConfig c;
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.012;
  c.box.bottom_wall = true;
  c.run.settle = false;
  c.run.kick = false;
  c.run.gravity_m_s2 = {0, 0, 0};
  auto grain = [](Vec3 x, double radius) {
    GrainSpec g;
    g.position_m = x;
    g.radius_m = radius;
    return g;
  };
  const double z = 0.004;
  const double x0 = 0.002, x1 = x0 + 2 * R - 0.05 * R, x2 = x1 + R + r - 0.10 * r,
               x3 = x2 + r + R - 0.20 * r;
  c.grains = {grain({x0, 0.006, z}, R), grain({x1, 0.006, z}, R), grain({x2, 0.006, z}, r),
              grain({x3, 0.006, z}, R), grain({0.008, 0.002, 0.98 * R}, R)};
  Simulation sim(c);
  // Sorted: 0.02 (wall), 0.05, 0.10, 0.20.
  EXPECT_NEAR(sim.overlap_quantile_rel(0.0), 0.02, 1e-9);
  EXPECT_NEAR(sim.overlap_quantile_rel(0.25), 0.02, 1e-9);
  EXPECT_NEAR(sim.overlap_quantile_rel(0.5), 0.05, 1e-9);
  EXPECT_NEAR(sim.overlap_quantile_rel(0.75), 0.10, 1e-9);
  EXPECT_NEAR(sim.overlap_quantile_rel(0.999), 0.20, 1e-9);
  EXPECT_NEAR(sim.overlap_quantile_rel(1.0), sim.stats().max_overlap_rel, 1e-12);
  EXPECT_EQ(sim.stats().contacts, 3);
  EXPECT_EQ(sim.stats().wall_contacts, 1);
}
