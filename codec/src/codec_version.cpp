#include "nmc/codec.h"
