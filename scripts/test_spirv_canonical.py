#!/usr/bin/env python3
"""Tests of spirv_canonical.py on hand-written disassemblies: a module whose declarations are
reordered and renumbered has the same form; one with another constant, another decoration on a
variable, another operand order or one instruction more does not."""
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import spirv_canonical  # noqa: E402

BASE = """; SPIR-V
; Bound: 20
               OpCapability Shader
               OpMemoryModel Logical GLSL450
               OpEntryPoint GLCompute %1 "main" %2
               OpExecutionMode %1 LocalSize 1 1 1
               OpDecorate %2 BuiltIn GlobalInvocationId
               OpDecorate %9 DescriptorSet 0
               OpDecorate %9 Binding 3
          %3 = OpTypeVoid
          %4 = OpTypeFunction %3
          %5 = OpTypeInt 32 0
          %6 = OpTypeVector %5 3
          %7 = OpTypePointer Input %6
          %2 = OpVariable %7 Input
          %8 = OpTypeFloat 32
         %10 = OpConstant %8 2
         %11 = OpConstant %8 1
         %12 = OpTypePointer Private %8
          %9 = OpVariable %12 Private
          %1 = OpFunction %3 None %4
         %13 = OpLabel
         %14 = OpLoad %8 %9
         %15 = OpFMul %8 %14 %10
         %16 = OpFAdd %8 %15 %11
               OpStore %9 %16
               OpReturn
               OpFunctionEnd
"""

# The same module, its declarations in another order and its ids renumbered.
REORDERED = """; SPIR-V
; Bound: 20
               OpCapability Shader
               OpMemoryModel Logical GLSL450
               OpEntryPoint GLCompute %1 "main" %2
               OpExecutionMode %1 LocalSize 1 1 1
               OpDecorate %19 Binding 3
               OpDecorate %19 DescriptorSet 0
               OpDecorate %2 BuiltIn GlobalInvocationId
          %3 = OpTypeVoid
          %4 = OpTypeFunction %3
          %8 = OpTypeFloat 32
         %11 = OpConstant %8 1
         %17 = OpTypePointer Private %8
         %19 = OpVariable %17 Private
          %5 = OpTypeInt 32 0
          %6 = OpTypeVector %5 3
          %7 = OpTypePointer Input %6
          %2 = OpVariable %7 Input
         %10 = OpConstant %8 2
          %1 = OpFunction %3 None %4
         %13 = OpLabel
         %14 = OpLoad %8 %19
         %15 = OpFMul %8 %14 %10
         %16 = OpFAdd %8 %15 %11
               OpStore %19 %16
               OpReturn
               OpFunctionEnd
"""


def form(text):
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
        f.write(text)
    try:
        return spirv_canonical.canonical(f.name)
    finally:
        os.unlink(f.name)


def main():
    failures = []

    def check(label, text, same):
        if (form(text) == form(BASE)) != same:
            failures.append(f"{label}: expected {'the same form' if same else 'another form'}")

    check("reordered and renumbered", REORDERED, True)
    check("another constant", BASE.replace("OpConstant %8 2", "OpConstant %8 3"), False)
    check("another binding", BASE.replace("Binding 3", "Binding 4"), False)
    check("operands swapped", BASE.replace("OpFMul %8 %14 %10", "OpFMul %8 %10 %14"), False)
    check("constants swapped in use", BASE.replace("OpFAdd %8 %15 %11", "OpFAdd %8 %15 %10"), False)
    check("one load more", BASE.replace("         %15 = OpFMul", "         %18 = OpLoad %8 %9\n         %15 = OpFMul"), False)
    for f in failures:
        print("FAIL:", f)
    print("test_spirv_canonical:", "FAIL" if failures else "OK (6 cases)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
