#include <geom/implicit/implicit.hpp>
#include "support/test_support.hpp"
using namespace geom;
TEST_CASE("smoke", "[implicit]") {
  const Solid s = sphere(1.0);
  const Tape t = compile(s.field());
  PointEvaluator ev(t);
  CHECK(ev.eval(vec3(2, 0, 0)) == Approx(1.0));
  IntervalEvaluator iv(t);
  const Interval r = iv.eval(Box3(vec3(1.5), vec3(2)));
  CHECK(r.lo > 0);
}
