from scanshade.cli import main

main(prog_name="scanshade")
