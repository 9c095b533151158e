#pragma once
// The unit of the stream: a block of consecutive samples of one quantity set.
#include <Eigen/Dense>
#include <cmath>

namespace taxidyn::stream {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Rows are samples (row i at step first_step + i, t = step·dt), columns channels.
// Storage is sized once to the window; `rows` says how many are valid.
struct Chunk {
  long first_step = 0;  // step index of row 0 [-]
  double dt = 0.0;      // sample step [time]
  int rows = 0;         // valid rows, ≤ data.rows()
  RowMatrix data;       // capacity × columns

  Chunk() = default;
  Chunk(int capacity, int columns, double step) : dt(step), data(capacity, columns) {
    data.setZero();
  }
  int capacity() const { return static_cast<int>(data.rows()); }
  int columns() const { return static_cast<int>(data.cols()); }
  // Time of row i [time]: step / rate when the step divides the time unit a whole number
  // of times (dt = 0.00025: t = n / 4000, the double nearest the true time, printed
  // "0.018" where n·dt gives "0.018000000000000002"), else step·dt.
  double time(int i) const {
    const double n = static_cast<double>(first_step + i);
    const double rate = std::round(1.0 / dt);
    return rate >= 1.0 && std::abs(rate * dt - 1.0) <= 1e-12 ? n / rate : n * dt;
  }
  // The first row whose step is a multiple of `every` (≥ 1): the rows a sink writing
  // every `every`-th sample takes are this one and every `every`-th after it.
  int firstRowOf(int every) const {
    return static_cast<int>((first_step + every - 1) / every * every - first_step);
  }
  auto valid() { return data.topRows(rows); }
  auto valid() const { return data.topRows(rows); }
};

}  // namespace taxidyn::stream
