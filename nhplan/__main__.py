from nhplan.cli import main

if __name__ == "__main__":
    main(prog_name="nhplan")
