// symscan-bench: wires benchmark subcommands.
#include <cstdio>
#include <string>
#include <vector>

namespace symscan::bench {
int RunFeaturesBench(const std::vector<std::string>& args);
int RunGenerate(const std::vector<std::string>& args);
int RunDetectBench(const std::vector<std::string>& args);
int RunEvalBench(const std::vector<std::string>& args);
int RunServiceBench(const std::vector<std::string>& args);
int RunPoissonBench(const std::vector<std::string>& args);
int RunMirrorBench(const std::vector<std::string>& args);
int RunLzfBench(const std::vector<std::string>& args);
int RunKeypointsBench(const std::vector<std::string>& args);
int RunTilesBench(const std::vector<std::string>& args);
}

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  if (cmd == "generate") return symscan::bench::RunGenerate(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "detect") return symscan::bench::RunDetectBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "eval") return symscan::bench::RunEvalBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "service") return symscan::bench::RunServiceBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "poisson") return symscan::bench::RunPoissonBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "mirror") return symscan::bench::RunMirrorBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "lzf") return symscan::bench::RunLzfBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "keypoints") return symscan::bench::RunKeypointsBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "tiles") return symscan::bench::RunTilesBench(std::vector<std::string>(argv + 2, argv + argc));
  if (cmd == "features") return symscan::bench::RunFeaturesBench(std::vector<std::string>(argv + 2, argv + argc));
  std::fprintf(stderr,
               "usage: symscan-bench generate facade|street|glyphs --out FILE.ply [--points N] [--noise M] [--seed S] [--stations K] [--floors F] [--bays B] [--buildings N]\n"
               "       symscan-bench detect [--sizes 1000000,8000000] [--threads N] [--min-match-score S] [--seed S]\n"
               "                            [--spacing median|area-weighted|density] [--epsilon-res E] [--stations K] [--scenes facade,street] [--split-concave 0|1] [--no-glyphs] [--no-noisy-facade] [--no-baseline] [FILE...]\n"
               "       symscan-bench features [--points N] [--threads N] [--k K] [--repeat R] [--out DIR] [FILE...]\n"
               "       symscan-bench eval [--set all|tuning|heldout|real] [--families letters,facade,mechanical,furniture,thin]\n"
               "                          [--seeds 1,2,3] [--scene-seeds S,...] [--conditions clean,noisy] [--threads N] [--write DIR] [--verbose]\n"
               "                          [--data DIR] [--models NAME,...] [--time-limit SECONDS]   (the real-model set)\n"
               "                          [--corner-window-scale S] [--smoothing-max-angle D] [--min-feature-voxels N]\n"
               "                          [--min-feature-support F] [--score-exponent E] [--trace-rounds R]\n"
               "                          [--max-flat-steps N] [--oriented-planes 0|1] [--voxel-size-res V]\n"
               "                          [--comparison-radius-cells C] [--epsilon-feat-factor F] [--mesh-lines exact|mls]\n"
               "                          [--border-lines 0|1] [--border-gap DEG] [--border-beyond N] [--segments 0|1] [--verify 0|1]\n"
               "                          [--mesh-parts 0|1] [--split-concave 0|1] [--concave-bend DEG] [--snap 0|1] [--min-group-points N]\n"
               "       symscan-bench mirror [--set all|tuning|heldout] [--poses P,...] [--conditions clean|noisy] [--threads N] [FILE...]\n"
               "       symscan-bench service [--upload-mb N] [--clients N] [--fetch-repeat R] [--postgres URL]\n"
               "                             [--coordination-points N] [--coordination-jobs N]\n"
               "       symscan-bench keypoints SCAN... [--max-points N] [--threads T] [--seed S]\n"
               "       symscan-bench tiles [SCAN] [--points N] [--buildings B] [--seed S] [--tile-size S] [--tile-overlap D] [--label-tolerance-feat F]\n"
               "                           [--threads T] [--server-replicas K --store postgresql://...] [--workdir DIR] [--keep]\n"
               "       symscan-bench poisson [--points N] [--repeat R]\n"
               "       symscan-bench lzf [--points N] [--repeat R] [FILE.pcd...]\n"
               "  eval: detection with defaults on independently built scenes (tests/eval), strict recall and\n"
               "  geometric precision per run, per family and for the tuning and held-out sets side by side.\n"
               "  mirror: global mirror planes of single objects with known planes (tuning and held-out sets),\n"
               "  clean and noisy: per true plane the angle and offset error, false planes, seconds; then each FILE.\n"
               "  tiles: tiled detection against one untiled run on a generated city block (or SCAN), scored the same way\n"
               "  keypoints: repeatability under noise (thesis 3.4.1) of our slippage keypoints vs PCL's\n"
               "  HarrisKeypoint3D (cut to our count) and ISSKeypoint3D, per scan, with the ratio to the best.\n"
               "  poisson: the Poisson-disc subsample vs the plain 27-cell greedy on an N-point city block\n"
               "  (default 8000000), at the validation and line-seed radii: medians, ratio, same-subset check.\n"
               "  lzf: PCD binary_compressed payloads (a generated N-point facade, default 4000000, and each\n"
               "  FILE.pcd) decoded by ours and by liblzf: medians, time ratio, peak RSS, same-output check.\n"
               "  service: upload and result-stream MB/s vs raw loopback copies; N concurrent clients\n"
               "  submitting and fetching a job each (exactly-once check, SubmitJob/GetJob p50/p99);\n"
               "  the job store's coordination cost (SQLite and PostgreSQL, 1/2/4 replicas, submit-to-claim\n"
               "  latency, store calls and statements per job vs SELECT 1, overhead vs a 1M-point job).\n"
               "  Generates an N-point facade scan (default 1000000) and prints, side by side,\n"
               "  our normal estimation vs PCL NormalEstimationOMP (same k, medians of R runs, ratio),\n"
               "  seconds per features stage and peak memory; then the same stages for each FILE.\n");
  return cmd.empty() || cmd == "help" ? 0 : 2;
}
