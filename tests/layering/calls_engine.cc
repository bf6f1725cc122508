// A source that calls the engine (Horde::create). Built twice by
// tests/layering/CMakeLists.txt: as part of the features layer, which the
// engine sits above, it must fail to link; as part of a layer above the
// engine it must link. Not part of the build of `all`.
#include "horde/engine/horde.h"

int main() {
  auto horde = horde::Horde::create(horde::HordeSpec{});
  return horde.ok() ? 0 : 1;
}
