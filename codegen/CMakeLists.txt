# filled in by the codegen work
