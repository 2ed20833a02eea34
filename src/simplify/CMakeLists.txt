# The QEM simplifier arrives with issue 4 ("gravifix simplify"); until then this module holds no
# code and the target only fixes the layout and the dependency direction (simplify -> mesh).
add_library(gravifix_simplify INTERFACE)
target_link_libraries(gravifix_simplify INTERFACE gravifix_mesh)
