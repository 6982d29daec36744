// The packet kernel for avx512 (see intersect_packet_body.hpp; flags in CMakeLists.txt).
#define QUADRICS_PACKET_ISA avx512
#define QUADRICS_PACKET_LANE lanes::Double8
#include "intersect_packet_body.hpp"
