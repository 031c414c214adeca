from nhplan.cli import main

main(prog_name="nhplan")
