//! Wrong sizes are compile errors, and the message names them.
//!
//! The expected messages (`compile_fail/*.stderr`) come from the pinned toolchain;
//! refresh them with `TRYBUILD=overwrite cargo test -p linalg --test compile_fail`
//! after a toolchain update.

#[test]
fn mismatched_dimensions_do_not_compile() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/compile_fail/*.rs");
}
