/*
 * facetoon/facetoon.h - umbrella header of libfacetoon.
 *
 * Pipeline: photo -> detect (detect.h) -> 68 landmarks (shape.h) -> rig and
 * expression fields (rig.h, expr.h) + caricature map (caricature.h) -> one
 * backward map (warp.h) -> toon style (toon.h) -> encoders (encode.h).
 */
#ifndef FACETOON_FACETOON_H
#define FACETOON_FACETOON_H

#include "facetoon/core.h"
#include "facetoon/image.h"
#include "facetoon/output.h"
#include "facetoon/landmarks.h"
#include "facetoon/warp.h"
#include "facetoon/detect.h"
#include "facetoon/shape.h"
#include "facetoon/rig.h"
#include "facetoon/expr.h"
#include "facetoon/caricature.h"
#include "facetoon/toon.h"
#include "facetoon/encode.h"
#include "facetoon/pipeline.h"
#include "facetoon/driver.h"

#endif
