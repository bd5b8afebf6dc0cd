// Uses the installed headers and library; exits non-zero on a wrong answer.
#include <cstdio>
#include <cstring>

#include <geom/core/core.hpp>

int main() {
  const geom::Interval a(-1.0, 2.0);
  const geom::Interval s = geom::square(a);
  geom::Box3 b;
  b.expand(geom::vec3(0.0)).expand(geom::vec3(1.0, 2.0, 3.0));
  const bool ok = s.lo == 0.0 && s.hi >= 4.0 && b.volume() == 6.0 &&
                  std::strlen(geom::version()) > 0;
  std::printf("libgeom %s: %s\n", geom::version(), ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
