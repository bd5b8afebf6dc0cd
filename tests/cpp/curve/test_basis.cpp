#include <numeric>

#include <geom/curve/basis.hpp>

#include "support/test_support.hpp"

using namespace geom;

TEST_CASE("basis: The NURBS Book example 2.3", "[curve]") {
  // Degree 2, U = {0,0,0,1,2,3,4,4,5,5,5}, u = 5/2: span 4, N = 1/8, 3/4, 1/8.
  const std::vector<double> U = {0, 0, 0, 1, 2, 3, 4, 4, 5, 5, 5};
  CHECK(find_span(2, U, 2.5) == 4);
  const auto N = basis_functions(2, U, 2.5);
  REQUIRE(N.size() == 3);
  CHECK(N[0] == Approx(0.125).margin(1e-15));
  CHECK(N[1] == Approx(0.75).margin(1e-15));
  CHECK(N[2] == Approx(0.125).margin(1e-15));
  // Derivatives at 2.5 (from the closed forms of Ex. 2.3: N'_{2,2} = -(u-2)... ).
  const auto D = basis_function_derivatives(2, U, 2.5, 2);
  REQUIRE(D.size() == 3);
  CHECK(D[0][0] == Approx(0.125));
  CHECK(D[1][0] == Approx(-0.5));  // N_{2,2} = (3-u)^2/2 → -(3-u)
  CHECK(D[1][1] == Approx(0.0).margin(1e-15));
  CHECK(D[1][2] == Approx(0.5));   // N_{4,2} = (u-2)^2/2 → (u-2)
  CHECK(D[2][0] == Approx(1.0));
  CHECK(D[2][1] == Approx(-2.0));
  CHECK(D[2][2] == Approx(1.0));
  CHECK(find_span(2, U, 5.0) == 7);
  CHECK(find_span(2, U, 0.0) == 2);
  CHECK(find_span(2, U, 4.0) == 7);  // U[7] = 4 <= u < U[8] = 5
  CHECK(knot_multiplicity(U, 4.0) == 2);
  CHECK(knot_multiplicity(U, 0.5) == 0);
  CHECK(knot_multiplicity(U, 5.0) == 3);
}

TEST_CASE("basis: partition of unity and derivative sums", "[curve]") {
  const int p = GENERATE(1, 2, 3, 4, 7);
  std::vector<double> U;
  for (int i = 0; i <= p; ++i) U.push_back(0.0);
  for (double k : {0.1, 0.25, 0.25, 0.6, 0.61, 0.9}) U.push_back(k);
  for (int i = 0; i <= p; ++i) U.push_back(1.0);
  for (double u : test::linspace(0.0, 1.0, 97)) {
    const auto N = basis_functions(p, U, u);
    CHECK(std::accumulate(N.begin(), N.end(), 0.0) == Approx(1.0).margin(1e-14));
    for (double v : N) CHECK(v >= -1e-15);
    const auto D = basis_function_derivatives(p, U, u, p + 1);
    for (std::size_t k = 1; k < D.size(); ++k) {
      double mag = 0.0;
      for (double v : D[k]) mag += std::fabs(v);
      CHECK(std::accumulate(D[k].begin(), D[k].end(), 0.0) == Approx(0.0).margin(1e-13 * (1 + mag)));
    }
    CHECK(D[static_cast<std::size_t>(p) + 1] == std::vector<double>(static_cast<std::size_t>(p) + 1, 0.0));
  }
}

TEST_CASE("basis: derivative equals the finite difference", "[curve]") {
  const std::vector<double> U = {0, 0, 0, 0, 0.3, 0.5, 0.8, 1, 1, 1, 1};
  const double h = 1e-6;
  for (double u : {0.1, 0.35, 0.55, 0.9}) {
    const auto D = basis_function_derivatives(3, U, u, 1);
    const auto a = basis_functions(3, U, u + h), b = basis_functions(3, U, u - h);
    for (int j = 0; j < 4; ++j) CHECK(D[1][static_cast<std::size_t>(j)] == Approx((a[static_cast<std::size_t>(j)] - b[static_cast<std::size_t>(j)]) / (2 * h)).epsilon(1e-7));
  }
}

TEST_CASE("basis: invalid input", "[curve]") {
  const std::vector<double> U = {0, 0, 0, 1, 2, 2, 2};
  CHECK_GEOM_ERROR(find_span(0, U, 0.5), InvalidArgument, "find_span: degree must be >= 1 (degree=0)");
  CHECK_GEOM_ERROR(find_span(3, U, 0.5), InvalidArgument, "need at least 2*degree+2 knots (degree=3, knots=7)");
  CHECK_GEOM_ERROR(find_span(2, U, 2.5), DomainError, "find_span: u=2.5 outside the domain [0, 2]");
  const std::vector<double> bad = {0, 0, 0, 1, 0.5, 2, 2, 2};
  CHECK_GEOM_ERROR(basis_functions(2, bad, 0.5), InvalidArgument,
                   "knots must be non-decreasing (knots[3]=1 > knots[4]=0.5)");
  const std::vector<double> nan = {0, 0, 0, NAN, 2, 2};
  CHECK_GEOM_ERROR(basis_functions(2, nan, 0.5), InvalidArgument, "knots must be finite (knots[3]=nan)");
  CHECK_GEOM_ERROR(basis_function_derivatives(2, U, 0.5, -1), InvalidArgument, "order must be in [0, 1024] (order=-1)");
}
