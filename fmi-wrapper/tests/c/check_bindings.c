/* The Rust FMI bindings against the official FMI 2.0 / 3.0 headers.
 *
 * Compiled (with -Werror) and linked against libfmi_wrapper.so by tests/c_bindings.rs.
 * rust_bindings.h is generated there from the binding records of fmi2.rs / fmi3.rs: it
 * re-declares every export with the C spelling of its Rust signature (a conflicting
 * declaration is an error), assigns every export to a pointer of the header's fmi…TYPE
 * (an incompatible pointer is an error), and asserts every type alias, constant and
 * struct layout against the header's. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

#include "rust_bindings.h"

int main(void) { return 0; }
