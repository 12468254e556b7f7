// `cwm rollout` writing a large output (15 MB), killed (SIGKILL) at seeded random moments while
// it replaces an older output: the file under the final name is always the complete old one or
// the complete new one, and anything else left is a recognised temporary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "robust/kill_support.hpp"
#include "support/run.hpp"

namespace cwm::test {
namespace {
namespace fs = std::filesystem;

TEST(KillRollout, TheOutputIsTheCompleteOldOrTheCompleteNewFile) {
  Scratch s("kill_rollout");
  std::ofstream(s / "config.json") << R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8})";
  ASSERT_EQ(run_cwm("init --config " + (s / "config.json") + " --seed 3 --out " + (s / "w.safetensors"), s.dir).code, 0);
  ASSERT_EQ(run_cwm("sample-inputs --weights " + (s / "w.safetensors") + " --batch 8000 --horizon 12 --radius 0.99 --seed 4 --out " +
                        (s / "in.safetensors"),
                    s.dir)
                .code,
            0);
  const std::string base = cwm_binary() + " rollout --weights " + (s / "w.safetensors") + " --inputs " + (s / "in.safetensors");
  ASSERT_GT(seconds_to_run(base + " --seed 1 --out " + (s / "old.safetensors")), 0);
  const double seconds = seconds_to_run(base + " --seed 2 --out " + (s / "new.safetensors"));
  ASSERT_GT(seconds, 0);
  const std::string old_bytes = slurp(s / "old.safetensors"), new_bytes = slurp(s / "new.safetensors");
  ASSERT_GT(new_bytes.size(), 10u << 20);
  ASSERT_NE(old_bytes, new_bytes);

  int killed = 0, old_seen = 0, new_seen = 0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    fs::copy_file(s / "old.safetensors", s / "out.safetensors", fs::copy_options::overwrite_existing);
    // Kill moments from half the run time to 1.5 times it: the write is at its end.
    killed += run_and_kill_after(base + " --seed 2 --out " + (s / "out.safetensors"), seconds * (0.5 + kill_fraction(1818, k)));
    const std::string now = slurp(s / "out.safetensors");
    EXPECT_TRUE(now == old_bytes || now == new_bytes) << "kill " << k << ": a file of " << now.size() << " bytes";
    old_seen += now == old_bytes, new_seen += now == new_bytes;
    EXPECT_TRUE(unexpected_entries(s.dir, {"config.json", "w.safetensors", "in.safetensors", "old.safetensors", "new.safetensors",
                                           "out.safetensors", "stdout.txt", "stderr.txt"})
                    .empty());
  }
  EXPECT_GT(killed, 0) << "no run was still going when its kill came";
  std::printf("rollout kills: %d of 10 runs killed; the old file %d times, the new one %d times\n", killed, old_seen, new_seen);
}

}  // namespace
}  // namespace cwm::test
