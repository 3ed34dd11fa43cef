// TQC's quantile Huber loss and its gradient, fused for the CPU. The torch form (learners/tqc.py)
// takes ~40 small tensor ops (three searchsorted, eight gathers, float64 casts) and their autograd
// graph; here one pass per row does the same arithmetic in double precision.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace py = pybind11;
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// The numbers of elements of the ascending t[0..n) (n >= 1) below x0, x1 and x2 (std::lower_bound's
// indices), without branches: each comparison picks its half by a conditional move, and the three
// searches run in one loop, so the CPU overlaps their load chains (three std::lower_bound calls
// measured 3x slower here).
static inline void count_below(const double* t, int64_t n, double x0, double x1, double x2, int64_t* out) {
  const double *b0 = t, *b1 = t, *b2 = t;
  while (n > 1) {
    const int64_t half = n / 2;
    b0 = b0[half] < x0 ? b0 + half : b0;
    b1 = b1[half] < x1 ? b1 + half : b1;
    b2 = b2[half] < x2 ? b2 + half : b2;
    n -= half;
  }
  out[0] = (b0 - t) + (*b0 < x0);
  out[1] = (b1 - t) + (*b1 < x1);
  out[2] = (b2 - t) + (*b2 < x2);
}

// Mean quantile Huber loss of `quantiles` [S, B, M] (at tau_i = (i + 0.5) / M) against the
// ascending atoms [B, A], and its gradient with respect to the quantiles. With d = t - q the
// atoms fall in four ranges (d < -kappa, -kappa <= d < 0, 0 <= d < kappa, d >= kappa) where the
// loss is linear or quadratic in t, so the count, sum t and sum t^2 over each range (prefix sums,
// the range ends found by binary search) give loss and gradient exactly.
static py::tuple quantile_huber(const FloatArray& quantiles, const FloatArray& atoms, double kappa) {
  if (quantiles.ndim() != 3 || atoms.ndim() != 2 || atoms.shape(0) != quantiles.shape(1))
    throw std::invalid_argument("quantiles must be [S, B, M] and atoms [B, A]");
  if (!(kappa > 0)) throw std::invalid_argument("kappa must be > 0");
  if (atoms.shape(1) < 1) throw std::invalid_argument("atoms must hold at least one atom per row");
  const int64_t s = quantiles.shape(0), b = quantiles.shape(1), m = quantiles.shape(2), a = atoms.shape(1);
  FloatArray grad({s, b, m});
  const float* q_in = quantiles.data();
  const float* t_in = atoms.data();
  float* g_out = grad.mutable_data();
  const double scale = 1.0 / (double(s) * b * m * a * kappa);  // the mean over pairs, over kappa
  double total = 0.0;
  {
    py::gil_scoped_release release;
    std::vector<double> t(a), p1(a + 1), p2(a + 1);  // p1[k], p2[k]: sums of the k smallest atoms, squared
    for (int64_t r = 0; r < b; ++r) {
      p1[0] = p2[0] = 0.0;
      for (int64_t k = 0; k < a; ++k) {
        t[k] = t_in[r * a + k];
        p1[k + 1] = p1[k] + t[k];
        p2[k + 1] = p2[k] + t[k] * t[k];
      }
      for (int64_t set = 0; set < s; ++set) {
        for (int64_t i = 0; i < m; ++i) {
          const int64_t at = (set * b + r) * m + i;
          const double q = q_in[at], tau = (i + 0.5) / m;
          int64_t edge[3];
          count_below(t.data(), a, q - kappa, q, q + kappa, edge);
          const int64_t e1 = edge[0], e2 = edge[1], e3 = edge[2];
          const double n0 = e1, n1 = e2 - e1, n2 = e3 - e2, n3 = a - e3;
          const double s0 = p1[e1], s1 = p1[e2] - p1[e1], s2 = p1[e3] - p1[e2], s3 = p1[a] - p1[e3];
          const double sq1 = p2[e2] - p2[e1], sq2 = p2[e3] - p2[e2];
          const double far_below = kappa * (n0 * (q - 0.5 * kappa) - s0);
          const double near_below = 0.5 * (sq1 - 2.0 * q * s1 + n1 * q * q);
          const double near_above = 0.5 * (sq2 - 2.0 * q * s2 + n2 * q * q);
          const double far_above = kappa * (s3 - n3 * (q + 0.5 * kappa));
          total += (1.0 - tau) * (far_below + near_below) + tau * (near_above + far_above);
          const double slope = (1.0 - tau) * (kappa * n0 + n1 * q - s1) + tau * (n2 * q - s2 - kappa * n3);
          g_out[at] = float(slope * scale);
        }
      }
    }
  }
  return py::make_tuple(total * scale, grad);
}

PYBIND11_MODULE(_quantile_kernels, mod) {
  mod.doc() = "TQC's fused CPU quantile Huber loss and its gradient";
  mod.def("quantile_huber", &quantile_huber, py::arg("quantiles"), py::arg("atoms"), py::arg("kappa"));
}
