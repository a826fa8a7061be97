// Moved to service/include/mvpd/service/transport_options.hpp (shared with the daemon).
#pragma once
#include "mvpd/service/transport_options.hpp"
