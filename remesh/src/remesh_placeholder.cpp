#include "nmc/remesh.h"
