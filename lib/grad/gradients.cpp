#include "grad/gradients.hpp"

namespace cwm {

bool is_trainable(const std::string& name, ParamRole role) {
  if (role != ParamRole::Weight) return false;
  auto ends_with = [&](const std::string& s) {
    return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  // The velocity terms of ChristoffelQuery exist in the state dict but no velocity is ever passed.
  return !ends_with(".query.W_Qv.weight") && !ends_with(".query.W_Qzv");
}

Gradients::Gradients(const ModelConfig& c, const WorldModelParams<double>& like) : cfg_(c), g_(like) {
  visit_params<double>(g_, cfg_, [&](const std::string& name, Mat<double>& m, const std::vector<int64_t>&, ParamRole role) {
    if (is_trainable(name, role)) m.setZero();
    else m.resize(0, 0);
  });
}

void Gradients::visit(const TrainableVisitor<double>& f) { visit_trainable<double>(g_, cfg_, f); }

std::vector<std::string> Gradients::names() const {
  std::vector<std::string> n;
  WorldModelParams<double> copy = g_;
  visit_trainable<double>(copy, cfg_, [&](const std::string& name, Mat<double>&, const std::vector<int64_t>&) { n.push_back(name); });
  return n;
}

const Mat<double>& Gradients::at(const std::string& name) const {
  const Mat<double>* found = nullptr;
  auto& self = const_cast<WorldModelParams<double>&>(g_);  // visit_params takes a mutable reference; nothing is written
  visit_trainable<double>(self, cfg_, [&](const std::string& n, Mat<double>& m, const std::vector<int64_t>&) {
    if (n == name) found = &m;
  });
  if (!found) throw InputError("no trainable weight named '" + name + "'");
  return *found;
}

void Gradients::set_zero() {
  visit([](const std::string&, Mat<double>& m, const std::vector<int64_t>&) { m.setZero(); });
}

double Gradients::squared_norm() const {
  double s = 0;
  auto& self = const_cast<WorldModelParams<double>&>(g_);
  visit_trainable<double>(self, cfg_, [&](const std::string&, Mat<double>& m, const std::vector<int64_t>&) { s += m.squaredNorm(); });
  return s;
}

void Gradients::scale(double s) {
  visit([&](const std::string&, Mat<double>& m, const std::vector<int64_t>&) { m *= s; });
}

void Gradients::add(const Gradients& other, double s) {
  std::vector<const Mat<double>*> theirs;
  auto& o = const_cast<WorldModelParams<double>&>(other.g_);
  visit_trainable<double>(o, other.cfg_, [&](const std::string&, Mat<double>& m, const std::vector<int64_t>&) { theirs.push_back(&m); });
  size_t i = 0;
  visit([&](const std::string& name, Mat<double>& m, const std::vector<int64_t>&) {
    if (i >= theirs.size() || theirs[i]->rows() != m.rows() || theirs[i]->cols() != m.cols())
      throw InputError("Gradients::add: gradient sets of different models (at " + name + ")");
    m += s * *theirs[i++];
  });
}

}  // namespace cwm
