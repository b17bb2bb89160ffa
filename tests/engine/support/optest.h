/*
 * optest.h - the set-up of the tests that call the engine's internal operator API
 * (internal.h: el_topology_build, el_build_laplacian, el_build_energy, ...): a mesh's
 * topology and a started cholmod_common. On top of testmesh.h; exits through TM_CHECK.
 *
 *   ToOperators o;
 *   to_setup(&o, &mesh);          topology built (must succeed), CHOLMOD started
 *   ... el_build_energy(&o.topo, mesh.co, &params, NULL, NULL, &o.cc, &err) ...
 *   to_teardown(&o);              CHOLMOD finished, checked to hold nothing (every object
 *                                 the test made was freed), topology freed
 */
#ifndef OPTEST_H
#define OPTEST_H

#include "internal.h"
#include "testmesh.h"

typedef struct ToOperators {
  ElTopology topo;
  cholmod_common cc;
} ToOperators;

void to_setup(ToOperators *o, const TmMesh *m);
void to_teardown(ToOperators *o);

#endif /* OPTEST_H */
