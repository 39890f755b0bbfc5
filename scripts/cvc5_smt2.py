"""Runs an SMT-LIB2 script, read from standard input, with cvc5's Python API.

PyPI's cvc5 wheel ships the library and its Python bindings, not a command-line program:
this is the program stackstl runs as its `cvc5` portfolio route (src/external.rs). It
prints what each command prints (`sat`, `unsat`, `unknown`, the values asked for), as
the cvc5 binary would. Usage: PYTHONPATH=<the wheel's folder> python3 cvc5_smt2.py < in.smt2
"""
import sys

import cvc5


def main():
    solver = cvc5.Solver()
    symbols = cvc5.SymbolManager(solver)
    parser = cvc5.InputParser(solver, symbols)
    parser.setStringInput(cvc5.InputLanguage.SMT_LIB_2_6, sys.stdin.read(), "stdin")
    while True:
        command = parser.nextCommand()
        if command.isNull():
            break
        out = command.invoke(solver, symbols)
        if out:
            sys.stdout.write(out if out.endswith("\n") else out + "\n")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
