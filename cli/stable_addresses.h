// Byte-identical IFC output between runs.
//
// IFC++'s geometry (its Carve boolean operations) orders and hashes some objects by their
// addresses, so with address-space layout randomisation the same IFC file gives slightly
// different triangles from one run to the next (AC11-Institute: three runs, three outputs; with
// randomisation off, three identical ones). mepack's own stages are deterministic, so the CLI
// re-executes itself once with randomisation off when a command reads IFC.
#pragma once

namespace mepack::cli {

// When an argument names an .ifc file, address randomisation is on for this process and the
// environment does not say MEPACK_KEEP_ASLR=1: turns it off (personality ADDR_NO_RANDOMIZE) and
// re-executes /proc/self/exe with the same arguments. Returns normally when nothing is to be done
// or the system refuses (a seccomp profile, no /proc): the run is then as before, only not
// reproducible across runs for IFC input.
void reexecWithStableAddressesForIfc(int argc, char** argv);

}  // namespace mepack::cli
