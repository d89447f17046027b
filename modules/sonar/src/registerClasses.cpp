#include "amm/sonar/registerClasses.h"

#include <mrpt/core/initializer.h>
#include <mrpt/rtti/CObject.h>

#include "amm/sonar/CObservationSideScan.h"

namespace amm::sonar
{
void registerClasses() { mrpt::rtti::registerClass(CLASS_ID(amm::CObservationSideScan)); }
}  // namespace amm::sonar

// Runs when the shared library is loaded, so stock tools that load it with
// `rawlog-edit -p libamm_sonar.so` know the classes too.
MRPT_INITIALIZER(amm_sonar_register) { amm::sonar::registerClasses(); }
