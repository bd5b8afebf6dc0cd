#pragma once
/// @file
/// Everything in the core module.
#include <geom/core/box.hpp>
#include <geom/core/error.hpp>
#include <geom/core/interval.hpp>
#include <geom/core/progress.hpp>
#include <geom/core/types.hpp>
#include <geom/core/version.hpp>
