"""Testing-machine exports into the condition folders the discrepancy workflow reads.

    /usr/bin/python3.11 -m discrepancy import FILE_OR_FOLDER... --out measured/a40_50N \\
        --set test.type=bending --set bead.cone_angle_deg=40 --set test.pretension_N=50

One module a step, in the order the data goes:

    text_table.py   bytes -> blocks of numbers with their names, units and line numbers (encoding,
                    delimiter, decimal comma, header block, one block after another); nothing vendor-specific
    vendors.py      which software wrote the file (from its header), and the column names each uses
    units.py        a column's unit text -> the factor to mm, N or s (pint), refused when unknown
    specimens.py    blocks -> specimens: columns chosen by name and unit, side-by-side specimens, sign,
                    zero offsets, the cycle, loading and unloading split at the turnaround, a travel that jumps
    command.py      the command line: reads every file, says what it took from where, writes the folder
                    whole or not at all

What each vendor's layout is, and which were checked against a real file, is in docs/guide.md
("From your testing machine to a verdict").
"""
