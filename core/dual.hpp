#pragma once
// Forward-mode automatic differentiation with a fixed number of directions.
//
// Dual<S, N> carries a value of scalar type S and N directional derivatives.
// S may itself be a Dual, which gives second derivatives (Dual<Dual<double, N>, N>).
// Everything lives on the stack: no heap allocation, so AD can run inside the
// time-critical phases.  Functions that need more than N directions evaluate in
// chunks of N (see core/model.hpp).
#include <array>
#include <cmath>
#include <type_traits>

namespace ocplab::ad {

template <class S, int N>
struct Dual {
  static_assert(N > 0, "a Dual needs at least one direction");
  using Scalar = S;
  static constexpr int kDirections = N;

  S v{};                  // value
  std::array<S, N> d{};   // derivatives along the N seeded directions

  constexpr Dual() = default;
  // Constants (derivative zero) convert implicitly so that model code can write
  // `T(0.5) * x` or `x + 1.0` for any scalar type T.
  constexpr Dual(double value) : v(value) {}  // NOLINT(google-explicit-constructor)
  // A constant of the inner scalar type (nested duals for second derivatives).
  constexpr explicit Dual(const S& value)
    requires(!std::is_same_v<S, double>)
      : v(value) {}
  constexpr Dual(const S& value, int direction) : v(value) { d[direction] = S(1.0); }

  Dual& operator+=(const Dual& o) {
    v += o.v;
    for (int i = 0; i < N; ++i) d[i] += o.d[i];
    return *this;
  }
  Dual& operator-=(const Dual& o) {
    v -= o.v;
    for (int i = 0; i < N; ++i) d[i] -= o.d[i];
    return *this;
  }
  Dual& operator*=(const Dual& o) {
    for (int i = 0; i < N; ++i) d[i] = d[i] * o.v + v * o.d[i];
    v *= o.v;
    return *this;
  }
  Dual& operator/=(const Dual& o) {
    const S inv = S(1.0) / o.v;
    v *= inv;
    for (int i = 0; i < N; ++i) d[i] = (d[i] - v * o.d[i]) * inv;
    return *this;
  }
  Dual& operator*=(double s) {
    v *= s;
    for (int i = 0; i < N; ++i) d[i] *= s;
    return *this;
  }
};

template <class T>
struct IsDual : std::false_type {};
template <class S, int N>
struct IsDual<Dual<S, N>> : std::true_type {};
template <class T>
inline constexpr bool kIsDual = IsDual<T>::value;

/// The plain double underneath any (nested) dual number.
inline double value_of(double x) { return x; }
template <class S, int N>
double value_of(const Dual<S, N>& x) {
  return value_of(x.v);
}

// Chain rule helper: result value f, derivative scale df (d result = df * d x).
template <class S, int N>
Dual<S, N> chain(const Dual<S, N>& x, const S& f, const S& df) {
  Dual<S, N> r;
  r.v = f;
  for (int i = 0; i < N; ++i) r.d[i] = df * x.d[i];
  return r;
}

template <class S, int N>
Dual<S, N> operator-(const Dual<S, N>& a) {
  Dual<S, N> r;
  r.v = -a.v;
  for (int i = 0; i < N; ++i) r.d[i] = -a.d[i];
  return r;
}
template <class S, int N>
Dual<S, N> operator+(Dual<S, N> a, const Dual<S, N>& b) {
  return a += b;
}
template <class S, int N>
Dual<S, N> operator-(Dual<S, N> a, const Dual<S, N>& b) {
  return a -= b;
}
template <class S, int N>
Dual<S, N> operator*(const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  r.v = a.v * b.v;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
  return r;
}
template <class S, int N>
Dual<S, N> operator/(Dual<S, N> a, const Dual<S, N>& b) {
  return a /= b;
}
// Mixed operations with plain doubles avoid building a constant Dual.
template <class S, int N>
Dual<S, N> operator+(Dual<S, N> a, double b) {
  a.v += b;
  return a;
}
template <class S, int N>
Dual<S, N> operator+(double b, Dual<S, N> a) {
  a.v += b;
  return a;
}
template <class S, int N>
Dual<S, N> operator-(Dual<S, N> a, double b) {
  a.v -= b;
  return a;
}
template <class S, int N>
Dual<S, N> operator-(double b, const Dual<S, N>& a) {
  Dual<S, N> r = -a;
  r.v += b;
  return r;
}
template <class S, int N>
Dual<S, N> operator*(Dual<S, N> a, double b) {
  return a *= b;
}
template <class S, int N>
Dual<S, N> operator*(double b, Dual<S, N> a) {
  return a *= b;
}
template <class S, int N>
Dual<S, N> operator/(Dual<S, N> a, double b) {
  return a *= (1.0 / b);
}
template <class S, int N>
Dual<S, N> operator/(double a, const Dual<S, N>& b) {
  const S inv = S(1.0) / b.v;
  return chain(b, S(a) * inv, -(S(a) * inv) * inv);
}

// Comparisons look at values only (branches in model code pick a smooth piece).
template <class S, int N>
bool operator<(const Dual<S, N>& a, const Dual<S, N>& b) {
  return a.v < b.v;
}
template <class S, int N>
bool operator>(const Dual<S, N>& a, const Dual<S, N>& b) {
  return a.v > b.v;
}
template <class S, int N>
bool operator<(const Dual<S, N>& a, double b) {
  return a.v < b;
}
template <class S, int N>
bool operator>(const Dual<S, N>& a, double b) {
  return a.v > b;
}

using std::abs;
using std::atan2;
using std::cos;
using std::exp;
using std::log;
using std::sin;
using std::sqrt;

template <class S, int N>
Dual<S, N> sqrt(const Dual<S, N>& x) {
  const S s = sqrt(x.v);
  return chain(x, s, S(0.5) / s);
}
template <class S, int N>
Dual<S, N> sin(const Dual<S, N>& x) {
  return chain(x, S(sin(x.v)), S(cos(x.v)));
}
template <class S, int N>
Dual<S, N> cos(const Dual<S, N>& x) {
  return chain(x, S(cos(x.v)), S(-sin(x.v)));
}
template <class S, int N>
Dual<S, N> exp(const Dual<S, N>& x) {
  const S e = exp(x.v);
  return chain(x, e, e);
}
template <class S, int N>
Dual<S, N> log(const Dual<S, N>& x) {
  return chain(x, S(log(x.v)), S(1.0) / x.v);
}
/// |x| with derivative sign(x) (0 at x = 0, the subgradient of smallest norm).
template <class S, int N>
Dual<S, N> abs(const Dual<S, N>& x) {
  const double s = value_of(x.v) > 0.0 ? 1.0 : (value_of(x.v) < 0.0 ? -1.0 : 0.0);
  return chain(x, S(s) * x.v, S(s));
}
template <class S, int N>
Dual<S, N> atan2(const Dual<S, N>& y, const Dual<S, N>& x) {
  const S r2 = x.v * x.v + y.v * y.v;
  Dual<S, N> r;
  r.v = atan2(y.v, x.v);
  for (int i = 0; i < N; ++i) r.d[i] = (x.v * y.d[i] - y.v * x.d[i]) / r2;
  return r;
}

}  // namespace ocplab::ad
