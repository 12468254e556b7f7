// Basic array types. A batch of B points in R^D is a row-major B x D matrix: one point a row,
// so that a linear layer over the batch is a single matrix product  Y = X W^T.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace cwm {

template <class T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class T>
using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <class T>
using RowVec = Eigen::Matrix<T, 1, Eigen::Dynamic>;

using Index = Eigen::Index;

// One error type for every "the input is wrong" condition; its what() is the one-line
// message the CLI prints.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Casts a matrix of one scalar type to another (double weights into a Jet or float model).
template <class To, class From>
Mat<To> cast(const Mat<From>& m) {
  Mat<To> out(m.rows(), m.cols());
  for (Index i = 0; i < m.size(); ++i) out.data()[i] = To(m.data()[i]);
  return out;
}

}  // namespace cwm
