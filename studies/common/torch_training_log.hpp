// The training log the PyTorch implementation wrote for the model it trained itself
// (results/model/torch-d32.train.log, a copy of ../shared/models/; its README says what it
// holds). Two kinds of line, as the reference's training script printed them:
//   step   64  |T|_F median 0.00358 max 0.00784  (59 s)   the Boris generator T = (h/2) beta
//       lambda^-2 F at the data's frames 0..7 of the first 256 sequences (median, largest)
//   step 64 loss 0.6980                                     the mini-batch loss of that step
// Any other non-blank line is an InputError naming the line, so a changed format is not misread.
#pragma once
#include <filesystem>
#include <vector>

namespace cwm::study {

struct TorchCurlEntry {
  long step = 0;
  double T_median = 0, T_max = 0;
};
struct TorchLossEntry {
  long step = 0;
  double loss = 0;
};
struct TorchTrainingLog {
  std::vector<TorchCurlEntry> curl;  // in file order
  std::vector<TorchLossEntry> loss;
};

TorchTrainingLog read_torch_training_log(const std::filesystem::path& path);

}  // namespace cwm::study
