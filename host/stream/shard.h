#pragma once
// Moved to host/jobs/shard.h (the job layer); this forwarding header stays until
// tools/python/ includes the new one.
#include "host/jobs/shard.h"
