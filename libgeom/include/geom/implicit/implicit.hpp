#pragma once
/// @file
/// Everything in the implicit module.
#include <geom/implicit/batch.hpp>
#include <geom/implicit/expr.hpp>
#include <geom/implicit/noise.hpp>
#include <geom/implicit/query.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/implicit/tape.hpp>
